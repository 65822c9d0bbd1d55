/* Typed3: Feedthrough3 with the types a float64 holds exactly only (see Feedthrough3.c). */
#define NUMBERS_ONLY
#include "Feedthrough3.c"
