// Fixture: a downward include, and one of a header of no module.
#include "low/low.h"
#include "orphan/orphan.h"
