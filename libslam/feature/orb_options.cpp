#include "feature/orb_options.h"
