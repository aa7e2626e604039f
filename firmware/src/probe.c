#include "armfw/arm_params.h"
#include <stdint.h>
int32_t probe(int32_t x);
int32_t probe(int32_t x) { return x * ARM_TICK_HZ; }
