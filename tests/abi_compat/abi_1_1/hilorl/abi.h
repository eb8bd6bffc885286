/* hilorl ABI: everything a plugin needs, in one include. */
#ifndef HILORL_ABI_H
#define HILORL_ABI_H
#include "hilorl/plugin.h"
#endif
