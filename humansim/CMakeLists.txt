# humansim/: the scripted human (hand, arm, handover behaviour), the turntable, and the judge.
vfas_library(vfas_humansim)
target_link_libraries(vfas_humansim PUBLIC vfas_twin)
