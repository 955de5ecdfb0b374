// A small dense convex quadratic programme, solved by Ipopt (Debian's coinor-libipopt), and its
// certificate computed here, independently of the solver:
//   minimise  J(q) = 1/2 q'H q + c'q + r   subject to   lo <= A q <= hi,   H positive definite.
// Used by the reflex reference (reference/reflex.h), whose programmes have tens to a few hundred
// variables and up to some thousands of dense rows.
#pragma once

#include <Eigen/Core>
#include <string>

namespace robian {

struct DenseQp {
  Eigen::MatrixXd H;
  Eigen::VectorXd c;
  double r = 0.0;
  Eigen::MatrixXd A;  // rows x variables
  Eigen::VectorXd lo, hi;

  double cost(const Eigen::VectorXd& q) const { return 0.5 * q.dot(H * q) + c.dot(q) + r; }
  // The largest amount by which q exceeds a row's bounds.
  double violation(const Eigen::VectorXd& q) const;
  // Weak duality: for any multipliers y (y_i > 0 pairs with hi_i, y_i < 0 with lo_i),
  //   J* >= min_q [J(q) + y'A q] - sum_i max(y_i hi_i, y_i lo_i),
  // closed-form since H is positive definite. A lower bound on every feasible q's cost.
  double dual_bound(const Eigen::VectorXd& y) const;
  // The unconstrained minimiser -H^-1 c.
  Eigen::VectorXd unconstrained() const;
};

struct DenseQpSolution {
  Eigen::VectorXd q, y;  // primal point and row multipliers
  int iterations = 0;
  bool solved = false;  // Ipopt reported an optimum
  std::string status;   // Ipopt's return status, for messages
};

// Ipopt's interior point with the QP's constant derivatives (Mehrotra predictor-corrector),
// then a polish: the rows Ipopt leaves active are solved as equalities exactly (KKT), kept when
// the result stays within every row and its multipliers have the right signs. Serialised
// internally (the linear solver behind Ipopt, MUMPS, is not reentrant). Throws nothing.
DenseQpSolution solve_dense_qp(const DenseQp& qp, const Eigen::VectorXd& start);

}  // namespace robian
