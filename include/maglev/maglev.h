/* maglev: the umbrella header. Includes every public topic header. */
#ifndef MAGLEV_H
#define MAGLEV_H
#include "maglev/base.h"
#include "maglev/guideway.h"
#endif
