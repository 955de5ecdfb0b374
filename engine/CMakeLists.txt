# The numerical engine: the CTRNN (eq. 5-8), TDBPTT (eq. 9-16, appendices A and B), network files,
# trajectories, the paper's loops. C++20 and Eigen; no Qt, no plant.
robian_library(robian_engine
  ctrnn.cc ctrnn.h history.cc history.h loop_model.h network_file.cc network_file.h paper_loops.cc
  paper_loops.h replay.cc replay.h tdbptt.cc tdbptt.h trajectory.cc trajectory.h
  PUBLIC robian_base Eigen3::Eigen)
