/* The one include for every armsil test, C or C++: CMocka with the headers it
 * needs first, wrapped in extern "C" because Debian's cmocka.h has no guards.
 * Include it after any other C++ header that might declare `fail`. */
#ifndef ARMSIL_TEST_H
#define ARMSIL_TEST_H
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#ifdef __cplusplus
/* CMocka defines a function-like macro fail(); the C++ streams declare
 * members named fail(), so they must be seen before cmocka.h. */
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>
extern "C" {
#endif
#include <cmocka.h>
#ifdef __cplusplus
}
#endif
#endif
