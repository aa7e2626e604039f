#include "armsil_test.h"
int32_t probe(int32_t x);
static void test_probe(void **s) { (void)s; assert_int_equal(probe(2), 2000); }
int main(void) { const struct CMUnitTest t[] = { cmocka_unit_test(test_probe) }; return cmocka_run_group_tests(t, NULL, NULL); }
