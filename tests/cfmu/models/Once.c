/* Once: Gain (y = k u) from a library that allows one live instance per process
 * (canBeInstantiatedOnlyOncePerProcess, as embedded code with static state does). */
#define GAIN_GUID "{3b8e2f71-5c4d-4a9e-9f1a-6d7c0e2b5a14}"
#define GAIN_ONCE fmi2True
#include "Gain.c"
