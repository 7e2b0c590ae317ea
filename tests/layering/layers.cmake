# A two-module layering for layering_test: low may include nothing, high
# may include low. low/low.h includes high/high.h (an upward include) and
# high/high.h includes orphan/orphan.h (a header of no module); the check
# must report both.
set(DIAMESH_MODULES low high)
set(FILES_low ${ROOT}/low/low.h)
set(BELOW_low)
set(FILES_high ${ROOT}/high/high.h)
set(BELOW_high low)
