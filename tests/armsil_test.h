/* The one include for every armsil test, C or C++: CMocka with the headers it
 * needs first, wrapped in extern "C" because Debian's cmocka.h has no guards. */
#ifndef ARMSIL_TEST_H
#define ARMSIL_TEST_H
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#ifdef __cplusplus
extern "C" {
#endif
#include <cmocka.h>
#ifdef __cplusplus
}
#endif
#endif
