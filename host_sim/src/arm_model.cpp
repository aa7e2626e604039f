// Placeholder translation unit so libarmsim always has an object; the JSON
// override of ArmModel lands here (arm_model_json.hpp).
#include "armsim/arm_model.hpp"
