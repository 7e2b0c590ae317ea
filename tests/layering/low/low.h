// Fixture: an upward include.
#include "high/high.h"
