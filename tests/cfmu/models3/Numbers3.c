/* Numbers3: Feedthrough3 with every numeric type, Int64 and UInt64 included, and no String or
 * Binary (see Feedthrough3.c): a system of them runs on the compiled kernel. */
#define NO_TEXT
#include "Feedthrough3.c"
