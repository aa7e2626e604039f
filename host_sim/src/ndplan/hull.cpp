#include "armsim/ndplan/hull.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>

extern "C" {
#include <glpk.h>
#include <libqhull_r/qhull_ra.h>
}

#include "armsim/ndplan/grid.hpp"

namespace armsim {
namespace nd {

bool HalfSpaces::contains(const double* x) const {
    const double* ak = a.data();
    for (size_t k = 0; k < b.size(); ++k, ak += dim) {
        double s = 0;
        for (int i = 0; i < dim; ++i) s += ak[i] * x[i];
        if (s > b[k]) return false;
    }
    return true;
}

double HalfSpaces::excess(const double* x) const {
    double worst = -HUGE_VAL;
    const double* ak = a.data();
    for (size_t k = 0; k < b.size(); ++k, ak += dim) {
        double s = 0;
        for (int i = 0; i < dim; ++i) s += ak[i] * x[i];
        worst = std::max(worst, s - b[k]);
    }
    return worst;
}

void check_hull_points(const double* pts, size_t k, int dim) {
    if (dim < kMinDim || dim > kMaxDim)
        throw std::invalid_argument("dimension must be in [2, 9], got " + std::to_string(dim));
    if (k < static_cast<size_t>(dim) + 1)
        throw std::invalid_argument("a hull in " + std::to_string(dim) + "-D needs at least " +
                                    std::to_string(dim + 1) + " points, got " + std::to_string(k));
    for (size_t j = 0; j < k; ++j)
        for (int i = 0; i < dim; ++i)
            if (!std::isfinite(pts[j * dim + i])) {
                std::ostringstream os;
                os << "point " << j << " coordinate " << i << " is not finite (" << pts[j * dim + i] << ")";
                throw std::invalid_argument(os.str());
            }
    Eigen::MatrixXd m(k, dim);
    for (size_t j = 0; j < k; ++j)
        for (int i = 0; i < dim; ++i) m(j, i) = pts[j * dim + i];
    m.rowwise() -= m.colwise().mean();
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues();
    int rank = 0;
    for (int i = 0; i < sv.size(); ++i) rank += sv[i] > 1e-9 * sv[0];
    if (rank < dim)
        throw std::invalid_argument("degenerate: the " + std::to_string(k) + " points span only " +
                                    std::to_string(rank) + " of the " + std::to_string(dim) +
                                    " dimensions (they lie in a " + std::to_string(rank) +
                                    "-dimensional flat), so they have no " + std::to_string(dim) + "-D hull");
}

namespace {

// Unit outward facet normals of conv(pts) (k points in d >= 2 dimensions)
// from Qhull, appended to `normals`.  Qhull's messages go to a memory
// stream so that a failure can be reported in the exception.
void qhull_normals(std::vector<double> pts, size_t k, int d, std::vector<double>* normals, QhullStats* st) {
    const auto t0 = std::chrono::steady_clock::now();
    char* buf = nullptr;
    size_t len = 0;
    FILE* err = open_memstream(&buf, &len);
    if (!err) throw std::runtime_error("Qhull: cannot open a message stream");
    qhT qh_qh;
    qhT* qh = &qh_qh;
    qh_zero(qh, err);
    // "qhull": the convex hull with Qhull's default merging (C-0, and Qx from
    // 5-D on), so coplanar pieces come back as one facet with one normal.
    char cmd[] = "qhull";
    const int exitcode = qh_new_qhull(qh, d, static_cast<int>(k), pts.data(), False, cmd, nullptr, err);
    size_t facets = 0;
    if (exitcode == 0) {
        facetT* facet;
        FORALLfacets {
            double n2 = 0;
            for (int i = 0; i < d; ++i) n2 += facet->normal[i] * facet->normal[i];
            const double inv = 1 / std::sqrt(n2);
            for (int i = 0; i < d; ++i) normals->push_back(facet->normal[i] * inv);
            ++facets;
        }
    }
    qh_freeqhull(qh, !qh_ALL);
    int curlong, totlong;
    qh_memfreeshort(qh, &curlong, &totlong);
    std::fclose(err);
    std::string msg(buf ? buf : "", len);
    std::free(buf);
    if (exitcode != 0) {
        // The first line names the Qhull error (QHnnnn ...).
        const size_t at = msg.find("QH");
        std::string line = msg.substr(at == std::string::npos ? 0 : at);
        line = line.substr(0, line.find('\n'));
        throw std::runtime_error("Qhull failed (exit " + std::to_string(exitcode) + "): " + line);
    }
    if (st) {
        ++st->hulls;
        st->facets += facets;
        st->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
}

// Appends u . x <= h_P(u) + sum |u_i| r_i for the normals u (lifted from the
// axes `axes` to all dim axes).
void add_supported(const double* pts, size_t k, int dim, const double* r, const std::vector<int>& axes,
                   const std::vector<double>& normals, HalfSpaces* out) {
    const size_t t = axes.size();
    for (size_t f = 0; f * t < normals.size(); ++f) {
        const double* u = &normals[f * t];
        double h = -HUGE_VAL;
        for (size_t j = 0; j < k; ++j) {
            double s = 0;
            for (size_t i = 0; i < t; ++i) s += u[i] * pts[j * dim + axes[i]];
            h = std::max(h, s);
        }
        double grow = 0;
        const size_t base = out->a.size();
        out->a.resize(base + dim, 0.0);
        for (size_t i = 0; i < t; ++i) {
            out->a[base + axes[i]] = u[i];
            grow += std::fabs(u[i]) * r[axes[i]];
        }
        out->b.push_back(h + grow);
    }
}

}  // namespace

HalfSpaces hull_halfspaces(const double* pts, size_t k, int dim, QhullStats* stats) {
    const double zero[kMaxDim] = {};
    return grown_halfspaces(pts, k, dim, zero, stats);
}

HalfSpaces grown_halfspaces(const double* pts, size_t k, int dim, const double* r, QhullStats* stats) {
    check_hull_points(pts, k, dim);
    HalfSpaces hs;
    hs.dim = dim;
    // Axes with r > 0 may drop out of a normal (set Z); the others never do.
    unsigned grown = 0;
    for (int i = 0; i < dim; ++i) {
        if (!std::isfinite(r[i]) || r[i] < 0)
            throw std::invalid_argument("growth r[" + std::to_string(i) + "] must be finite and >= 0");
        if (r[i] > 0) grown |= 1u << i;
    }
    const unsigned all = (1u << dim) - 1;
    // Every Z that is a subset of `grown`, Z != all axes; T = the complement.
    for (unsigned z = grown;; z = (z - 1) & grown) {
        if (z != all) {
            std::vector<int> axes;
            for (int i = 0; i < dim; ++i)
                if (!(z >> i & 1)) axes.push_back(i);
            std::vector<double> normals;
            if (axes.size() == 1) {
                normals = {1.0, -1.0};
            } else {
                std::vector<double> proj(k * axes.size());
                for (size_t j = 0; j < k; ++j)
                    for (size_t i = 0; i < axes.size(); ++i) proj[j * axes.size() + i] = pts[j * dim + axes[i]];
                qhull_normals(std::move(proj), k, static_cast<int>(axes.size()), &normals, stats);
            }
            add_supported(pts, k, dim, r, axes, normals, &hs);
        }
        if (z == 0) break;
    }
    return hs;
}

// ---- LP ---------------------------------------------------------------------

struct LpHull::Impl {
    glp_prob* lp = nullptr;
    int dim = 0;
    size_t k = 0;
    std::vector<double> pts;     // centred at `centre`
    double centre[kMaxDim] = {};
    glp_smcp parm;
};

LpHull::LpHull(const double* pts, size_t k, int dim) : impl_(new Impl) {
    Impl& m = *impl_;
    m.dim = dim;
    m.k = k;
    // Centred coordinates keep the matrix entries of the order of the
    // object's size, so GLPK's feasibility tolerance is relative to that.
    for (size_t j = 0; j < k; ++j)
        for (int i = 0; i < dim; ++i) m.centre[i] += pts[j * dim + i] / static_cast<double>(k);
    m.pts.resize(k * dim);
    for (size_t j = 0; j < k; ++j)
        for (int i = 0; i < dim; ++i) m.pts[j * dim + i] = pts[j * dim + i] - m.centre[i];
    glp_term_out(GLP_OFF);
    m.lp = glp_create_prob();
    glp_set_obj_dir(m.lp, GLP_MIN);
    glp_add_rows(m.lp, dim + 1);
    glp_add_cols(m.lp, static_cast<int>(k));
    // Rows 1..dim: sum_j lambda_j p_ji (bounds set per query); row dim+1:
    // sum_j lambda_j = 1.  Columns: lambda_j >= 0, objective 0.
    glp_set_row_bnds(m.lp, dim + 1, GLP_FX, 1.0, 1.0);
    std::vector<int> ind(dim + 2);
    std::vector<double> val(dim + 2);
    for (size_t j = 0; j < k; ++j) {
        const int col = static_cast<int>(j) + 1;
        glp_set_col_bnds(m.lp, col, GLP_LO, 0.0, 0.0);
        for (int i = 0; i < dim; ++i) {
            ind[i + 1] = i + 1;
            val[i + 1] = m.pts[j * dim + i];
        }
        ind[dim + 1] = dim + 1;
        val[dim + 1] = 1.0;
        glp_set_mat_col(m.lp, col, dim + 1, ind.data(), val.data());
    }
    glp_init_smcp(&m.parm);
    m.parm.msg_lev = GLP_MSG_OFF;
    // With a zero objective every basis is dual feasible, so after a bound
    // change the dual simplex starts from the last basis and either reaches
    // primal feasibility or proves there is none.
    m.parm.meth = GLP_DUALP;
}

LpHull::~LpHull() {
    if (impl_ && impl_->lp) glp_delete_prob(impl_->lp);
}

bool LpHull::contains(const double* x, const double* r) {
    Impl& m = *impl_;
    for (int i = 0; i < m.dim; ++i) {
        const double c = x[i] - m.centre[i];
        if (r[i] > 0)
            glp_set_row_bnds(m.lp, i + 1, GLP_DB, c - r[i], c + r[i]);
        else
            glp_set_row_bnds(m.lp, i + 1, GLP_FX, c, c);
    }
    ++solves_;
    int ret = glp_simplex(m.lp, &m.parm);
    if (ret != 0) {
        // A lost basis (singular, ill-conditioned): start again from an
        // advanced basis with the primal method.
        glp_adv_basis(m.lp, 0);
        glp_smcp p = m.parm;
        p.meth = GLP_PRIMAL;
        ret = glp_simplex(m.lp, &p);
    }
    if (ret != 0) {
        ++failures_;
        glp_std_basis(m.lp);
        return true;
    }
    return glp_get_prim_stat(m.lp) == GLP_FEAS;
}

}  // namespace nd
}  // namespace armsim
