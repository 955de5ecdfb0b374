#include "reference/dense_qp.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <mutex>
#include <vector>

namespace robian {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// The programme as Ipopt's TNLP: dense Jacobian A, dense lower triangle of H.
class QpProblem final : public Ipopt::TNLP {
 public:
  QpProblem(const DenseQp& qp, const Eigen::VectorXd& start, DenseQpSolution& out)
      : qp_(qp), start_(start), out_(out) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = static_cast<Index>(qp_.H.rows());
    m = static_cast<Index>(qp_.A.rows());
    nnz_jac = n * m;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    std::fill(x_l, x_l + n, -1e19);
    std::fill(x_u, x_u + n, 1e19);
    for (Index i = 0; i < m; ++i) g_l[i] = qp_.lo[i], g_u[i] = qp_.hi[i];
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index j = 0; j < n; ++j) x[j] = start_[j];
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    f = qp_.cost(Eigen::Map<const Eigen::VectorXd>(x, n));
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    Eigen::Map<Eigen::VectorXd>(g, n) = qp_.H * Eigen::Map<const Eigen::VectorXd>(x, n) + qp_.c;
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::Map<Eigen::VectorXd>(g, m) = qp_.A * Eigen::Map<const Eigen::VectorXd>(x, n);
    return true;
  }
  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* row, Index* col,
                  Number* values) override {
    Index k = 0;
    for (Index i = 0; i < m; ++i)
      for (Index j = 0; j < n; ++j, ++k) {
        if (values)
          values[k] = qp_.A(i, j);
        else
          row[k] = i, col[k] = j;
      }
    return true;
  }
  bool eval_h(Index n, const Number*, bool, Number sigma, Index, const Number*, bool, Index, Index* row,
              Index* col, Number* values) override {
    Index k = 0;
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j, ++k) {
        if (values)
          values[k] = sigma * qp_.H(i, j);
        else
          row[k] = i, col[k] = j;
      }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*,
                         Index m, const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    out_.q = Eigen::Map<const Eigen::VectorXd>(x, n);
    out_.y = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    out_.solved = status == Ipopt::SUCCESS;
  }

 private:
  const DenseQp& qp_;
  const Eigen::VectorXd& start_;
  DenseQpSolution& out_;
};

const char* status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "solved";
    case Ipopt::Solved_To_Acceptable_Level:
      return "solved to an acceptable level";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "iteration limit";
    default:
      return "failed";
  }
}

// Polish: the rows Ipopt leaves at a bound held as equalities and solved exactly (KKT), then
// refined as an active-set method would: rows whose multiplier has the wrong sign are freed,
// rows the exact solution exceeds are held. Kept only if it is within every row and optimal
// for its active set.
bool polish(const DenseQp& qp, DenseQpSolution& s) {
  const int n = static_cast<int>(qp.H.rows()), rows_total = static_cast<int>(qp.A.rows());
  if (rows_total == 0) return false;
  const Eigen::VectorXd g = qp.A * s.q;
  std::vector<int> side(rows_total, 0);  // +1 held at hi, -1 at lo
  for (int i = 0; i < rows_total; ++i) {
    const double scale = std::max(1.0, std::max(std::abs(qp.lo[i]), std::abs(qp.hi[i])));
    if (qp.hi[i] - g[i] < 1e-7 * scale)
      side[i] = +1;
    else if (g[i] - qp.lo[i] < 1e-7 * scale)
      side[i] = -1;
  }
  for (int round = 0; round < 20; ++round) {
    std::vector<int> rows;
    for (int i = 0; i < rows_total; ++i)
      if (side[i] != 0) rows.push_back(i);
    const int m = static_cast<int>(rows.size());
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
    Eigen::VectorXd rhs(n + m);
    kkt.topLeftCorner(n, n) = qp.H;
    rhs.head(n) = -qp.c;
    for (int k = 0; k < m; ++k) {
      kkt.block(n + k, 0, 1, n) = qp.A.row(rows[k]);
      kkt.block(0, n + k, n, 1) = qp.A.row(rows[k]).transpose();
      rhs[n + k] = side[rows[k]] > 0 ? qp.hi[rows[k]] : qp.lo[rows[k]];
    }
    // Held rows can be dependent (more rows than taps reach a bound together): the
    // least-norm solution of the consistent KKT system then serves.
    const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(kkt);
    Eigen::VectorXd sol = cod.solve(rhs);
    for (int refine = 0; refine < 3 && sol.allFinite(); ++refine) sol += cod.solve(rhs - kkt * sol);
    // A backward-stable solve: residual small against the system's own scale.
    if (!sol.allFinite() || (kkt * sol - rhs).norm() > 1e-10 * (kkt.norm() * sol.norm() + rhs.norm()))
      return false;
    const Eigen::VectorXd q = sol.head(n);
    bool changed = false;
    for (int k = 0; k < m; ++k)  // stationarity H q + c + A'y = 0: y > 0 at hi, y < 0 at lo
      if (sol[n + k] * side[rows[k]] < 0) side[rows[k]] = 0, changed = true;
    const Eigen::VectorXd gq = qp.A * q;
    for (int i = 0; i < rows_total; ++i) {
      if (side[i] != 0) continue;
      if (gq[i] > qp.hi[i] + 1e-13)
        side[i] = +1, changed = true;
      else if (gq[i] < qp.lo[i] - 1e-13)
        side[i] = -1, changed = true;
    }
    if (changed) continue;
    s.q = q;
    s.y.setZero(rows_total);
    for (int k = 0; k < m; ++k) s.y[rows[k]] = sol[n + k];
    return true;
  }
  return false;
}

}  // namespace

double DenseQp::violation(const Eigen::VectorXd& q) const {
  if (A.rows() == 0) return 0.0;
  const Eigen::VectorXd g = A * q;
  return std::max(0.0, std::max((g - hi).maxCoeff(), (lo - g).maxCoeff()));
}

double DenseQp::dual_bound(const Eigen::VectorXd& y) const {
  const Eigen::VectorXd g =
      c + (A.rows() ? Eigen::VectorXd(A.transpose() * y) : Eigen::VectorXd::Zero(c.size()));
  const Eigen::LLT<Eigen::MatrixXd> llt(H);
  if (llt.info() != Eigen::Success) return -INFINITY;
  double support = 0.0;
  for (int i = 0; i < y.size(); ++i) support += y[i] > 0 ? y[i] * hi[i] : y[i] * lo[i];
  return r - 0.5 * g.dot(llt.solve(g)) - support;
}

Eigen::VectorXd DenseQp::unconstrained() const { return H.llt().solve(-c); }

DenseQpSolution solve_dense_qp(const DenseQp& qp, const Eigen::VectorXd& start) {
  static std::mutex serial;
  const std::lock_guard<std::mutex> lock(serial);
  DenseQpSolution out;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-11);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-11);
  app->Options()->SetIntegerValue("max_iter", 500);
  app->Options()->SetStringValue("mehrotra_algorithm", "yes");
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    out.status = "Ipopt did not initialise";
    return out;
  }
  Ipopt::SmartPtr<Ipopt::TNLP> problem = new QpProblem(qp, start, out);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(problem);
  out.status = status_name(status);
  const Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  out.iterations = Ipopt::IsValid(stats) ? stats->IterationCount() : 0;
  if (out.q.size() == 0) return out;
  polish(qp, out);
  return out;
}

}  // namespace robian
