# The reference controllers the learner is measured against: none, the oracle (a box-constrained
# QP per period, dense_qp.h) and the certified reflex (a convex programme, IPOPT).
robian_library(robian_reference
  dense_qp.cc dense_qp.h reference_controllers.cc
  reference_controllers.h reflex.cc reflex_controller.cc reflex.h
  PUBLIC robian_plant Eigen3::Eigen
  PRIVATE PkgConfig::IPOPT)
