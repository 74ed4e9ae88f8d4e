sage_library(NAME sage_sim_lockstep CORE SOURCES lockstep.cc DEPS sage_common)
sage_test(NAME sim_lockstep_test SOURCES lockstep_test.cc DEPS sage_sim_lockstep)
