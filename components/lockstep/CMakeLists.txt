# The lockstep protocol (runtime, not simulation): the simulator's coordinator and the one
# consumer-side client every lockstep participant uses.
sage_library(NAME sage_lockstep CORE SOURCES coordinator.cc client.cc DEPS sage_common)
sage_test(NAME lockstep_test SOURCES coordinator_test.cc client_test.cc DEPS sage_lockstep)
