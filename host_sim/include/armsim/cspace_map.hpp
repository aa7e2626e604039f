/**
 * @file cspace_map.hpp
 * @brief The configuration-space map: a bit-packed occupancy grid over the
 *        joint ranges, certified so that a free node's whole cell is clear.
 *
 * Grid (docs/arm_model.md section 7): nodes at lo + k * spacing on each axis.
 * alpha wraps when its range is the full circle (no node duplicated at
 * +180 deg); sigma and eta include both ends.  At the default ranges:
 * 10 deg -> 36 x 23 x 33, 5 deg -> 72 x 45 x 65, 2 deg -> 180 x 111 x 161,
 * 1 deg -> 360 x 221 x 321 nodes.
 *
 * Certification ("certified" map method).  A node is free only if every
 * configuration in its cell -- the box node +- spacing/2 per joint, grown by
 * the joint-space margin (steady-state error e_ss + encoder error e_s) --
 * keeps every link capsule (radius link_radius) farther than the metric
 * margin (LIDAR error e_l + LIDAR resolution r_theta) from every obstacle,
 * and free of self-collision.  Since every point of the straight step from a
 * node to a 26-neighbour lies within spacing/2 (per joint) of one of the two
 * nodes, two free neighbours are joined by a clear straight step.
 *
 * The proof is a Lipschitz bound: moving the joints from the box centre by
 * at most (Ha, Hs, He) moves a point at distance t along link 3 by at most
 *     (t He + Rs Hs)(1 + Ha) + rho Ha,
 * Rs = the point's largest distance from the shoulder axis over the box,
 * rho = its distance from the base axis at the centre (link 2 and link 1
 * likewise).  The box is certified when each link's exact clearance at the
 * centre exceeds the required clearance plus that bound; a box that fails is
 * split (coarse-to-fine above the grid, sub-cells below it, up to
 * refine_depth levels).  This is the bound of docs/arm_model.md section 7
 * (0.96|da| + 0.87|ds| + 0.538|de|) made configuration-dependent.
 *
 * Thesis "method 2" (ch. 6.1.2, 6.1.3) is available for comparison:
 * obstacle points through inverse kinematics into C-space, then grown by the
 * margin in joint space.  It is optimistic; see build_cspace_map_method2.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"

namespace armsim {

/** Regular grid over the joint ranges of an ArmModel. */
struct JointGrid {
    double spacing = 0;          ///< node spacing (rad), the same on each axis
    JointVec lo{0, 0, 0};        ///< value of node 0 on each axis (rad)
    std::array<int, 3> n{0, 0, 0};  ///< node counts (alpha, sigma, eta)
    bool wrap_alpha = true;      ///< alpha node n[0]-1 neighbours node 0

    /**
     * Grid at spacing_deg over arm.q_min..q_max.  alpha wraps when its range
     * is 360 deg (then 360 / spacing must be an integer).
     * @throws std::invalid_argument for a spacing <= 0, < 0.1 deg, or one that
     *         does not divide a wrapping alpha range.
     */
    static JointGrid make(const ArmModel& arm, double spacing_deg);

    size_t size() const { return static_cast<size_t>(n[0]) * n[1] * n[2]; }
    size_t index(int ia, int is, int ie) const {
        return (static_cast<size_t>(ia) * n[1] + is) * n[2] + ie;
    }
    void coords(size_t idx, int* c) const {
        c[2] = static_cast<int>(idx % n[2]);
        const size_t r = idx / n[2];
        c[1] = static_cast<int>(r % n[1]);
        c[0] = static_cast<int>(r / n[1]);
    }
    /** Joint angles (rad) of node (ia, is, ie); alpha in [-pi, pi) when wrapping. */
    JointVec node(int ia, int is, int ie) const;
    JointVec node(size_t idx) const;
    /**
     * Coordinates of the node nearest to q (alpha compared the short way when
     * wrapping).  @return false when q is more than half a spacing outside
     * the grid on a non-wrapping axis.
     */
    bool nearest(const JointVec& q, int* c) const;
};

/**
 * The thesis's safety margin e_ss + e_l + r_theta + e_s (ch. 6.1.3), split by
 * the space each term lives in.  Joint-space terms grow every certified box;
 * metric terms add to the clearance every link must keep.
 */
struct SafetyMargin {
    double e_ss_rad = 2.0 * kRadPerDeg;   ///< steady-state tracking error (thesis ch. 5: 2 deg)
    double e_s_rad = 0.0;                 ///< encoder error (joint space, rad)
    double e_l_m = 1.3e-5;                ///< LIDAR accuracy at full reach (thesis 6.1.1), m
    double r_theta_m = 0.003;             ///< LIDAR resolution: sample spacing at full reach, m

    double joint_rad() const { return e_ss_rad + e_s_rad; }
    double metric_m() const { return e_l_m + r_theta_m; }
};

/** Self-collision geometry: link 3 against link 1 and a base column. */
struct SelfCollisionSpec {
    bool enabled = true;
    double column_radius_m = 0.04;   ///< vertical column under the base, radius (collision_check default)
    double column_height_m = 0.20;   ///< column axis from base.z - height up to base.z (a capsule)
};

/** Everything the certificate needs besides the arm and the obstacles. */
struct ClearanceSpec {
    double link_radius_m = ARM_LINK_RADIUS_M;  ///< capsule radius of every link
    SafetyMargin margin;
    SelfCollisionSpec self;
    int link3_pieces = 4;   ///< link 3 is certified in this many pieces (tighter bound)
    int refine_depth = 1;   ///< sub-cell splits tried before a node is declared blocked
};

class ObstacleIndex;  // host_sim/src/cspace/obstacle_index.hpp

/**
 * Exact-or-conservative clearance of the arm and box certification.
 * Obstacle distances are computed here (its own code path, independent of
 * collision_check.hpp: host_sim/src/cspace/distance_kernels.hpp, pinned
 * against geometry.hpp by test_cspace_distance): spheres and boxes exactly,
 * triangles exactly, point clouds through a two-level spatial grid with
 * exact point distances.
 * Thread-safe after construction (all methods const).
 */
class ClearanceCertifier {
public:
    ClearanceCertifier(const ArmModel& arm, const ObstacleSet& obs, const ClearanceSpec& spec);

    /**
     * True when every configuration in centre +- (half + joint margin)
     * (per joint, rad) is clear: obstacle distance of every link capsule >
     * link radius + metric margin, link 3 farther than 2 link radii from
     * link 1 and farther than link radius from the base column.  Boxes that
     * fail are split into 8 up to `depth` times.  Never optimistic.
     */
    bool certify_box(const JointVec& centre, const JointVec& half, int depth) const;

    /** certify_box(q, 0, spec.refine_depth + 2): the configuration with its margin tube. */
    bool certify_point(const JointVec& q) const;

    /**
     * True when every configuration on the straight joint-space segment a->b
     * (alpha the short way), grown by the joint margin, is certified: the
     * segment is covered by boxes at most max_step_rad long per joint, each
     * certified with refinement.
     */
    bool certify_segment(const JointVec& a, const JointVec& b, double max_step_rad) const;

    /**
     * Smallest obstacle clearance of the link capsules at q (surface distance
     * minus link radius, negative when penetrating), exact.  For diagnostics.
     */
    double obstacle_clearance(const JointVec& q) const;

    const ClearanceSpec& spec() const { return spec_; }
    const ArmModel& arm() const { return arm_; }

    // --- building blocks used by the map builder (per-link certificates) ---
    /** Link 1 certificate for alpha box (ca, Ha). */
    bool link1_ok(double alpha, double ha) const;
    /** Link 2 certificate for the (alpha, sigma) box. */
    bool link2_ok(double alpha, double sigma, double ha, double hs) const;
    /** Self-collision certificate for the (sigma, eta) box (alpha-invariant). */
    bool self_ok(double sigma, double eta, double hs, double he) const;
    /** Spheres that can matter inside a box (n < 0: all of them). */
    struct SphereSubset {
        static constexpr int kMax = 512;
        int n = -1;
        uint16_t idx[kMax];
    };
    /**
     * Link 3 test: 1 = certified, 0 = undecided, -1 = every configuration in
     * the box violates the clearance (so every cell inside is blocked).
     * Only the spheres in `in` are looked at (all when null); `keep`, when
     * given, receives those that come within the required clearance plus the
     * bound somewhere on link 3, i.e. the only ones any sub-box can fail on.
     */
    int link3_test(const JointVec& c, const JointVec& h, const SphereSubset* in = nullptr,
                   SphereSubset* keep = nullptr) const;
    /** Link 3 certificate with sub-box refinement. */
    bool link3_ok(const JointVec& c, const JointVec& h, int depth, const SphereSubset* in = nullptr) const;
    /**
     * True when link3_test certifies the box and every sub-box link3_ok(c, h,
     * depth) could test.  On a certifier of only the shapes two obstacle sets
     * differ by, true means every link-3 test inside the box has the same
     * outcome (and the same kept spheres) for both sets: each test compares
     * the smallest distance over the shapes with a need that depends on the
     * box alone.
     */
    bool link3_everywhere(const JointVec& c, const JointVec& h, int depth) const;

private:
    ArmModel arm_;
    ClearanceSpec spec_;
    std::vector<double> pieces_;  // link 3 piece boundaries t (m from the elbow)
    std::shared_ptr<const ObstacleIndex> obstacles_;  // in the base frame, shared by copies
};

/** How the map was made. */
enum class MapMethod { kCertified, kThesisMethod2 };

/** Options of build_cspace_map. */
struct MapOptions {
    double spacing_deg = 2.0;
    ClearanceSpec clearance;
    int threads = 2;          ///< worker threads; the result does not depend on it
    int block = 16;           ///< coarse block edge (nodes) of the coarse-to-fine pass
    bool progress = false;    ///< progress lines on stderr (also when stderr is a tty and the build is long)
};

/** Counters of a map build. */
struct MapStats {
    double build_s = 0;
    size_t nodes = 0;
    size_t free_nodes = 0;
    size_t link3_evaluations = 0;   ///< centre evaluations of the link-3 certificate
    size_t bytes = 0;               ///< bytes held by the occupancy bits
};

/** The occupancy grid.  Bit set = free. */
class CSpaceMap {
public:
    CSpaceMap() = default;
    CSpaceMap(const JointGrid& g, MapMethod m);

    const JointGrid& grid() const { return grid_; }
    MapMethod method() const { return method_; }
    bool free(int ia, int is, int ie) const {
        const size_t b = bit(ia, is, ie);
        return (bits_[b >> 6] >> (b & 63)) & 1u;
    }
    bool free(size_t idx) const {
        int c[3];
        grid_.coords(idx, c);
        return free(c[0], c[1], c[2]);
    }
    void set_free(int ia, int is, int ie, bool f) {
        const size_t b = bit(ia, is, ie);
        if (f)
            bits_[b >> 6] |= (uint64_t{1} << (b & 63));
        else
            bits_[b >> 6] &= ~(uint64_t{1} << (b & 63));
    }
    /** Bit position of a node (for searches that step by constant offsets). */
    size_t bit_of(int ia, int is, int ie) const { return bit(ia, is, ie); }
    bool free_bit(size_t b) const { return (bits_[b >> 6] >> (b & 63)) & 1u; }
    /** 64 bits at once: bits 64 w .. 64 w + 63 (for walks over the set bits). */
    uint64_t word(size_t w) const { return bits_[w]; }
    size_t count_free() const;
    size_t bytes() const { return bits_.size() * sizeof(uint64_t); }

private:
    // Each alpha slab starts on a 64-bit word so threads owning different
    // alpha ranges never write the same word.
    size_t bit(int ia, int is, int ie) const {
        return static_cast<size_t>(ia) * slab_bits_ + static_cast<size_t>(is) * grid_.n[2] + ie;
    }
    JointGrid grid_;
    MapMethod method_ = MapMethod::kCertified;
    size_t slab_bits_ = 0;
    std::vector<uint64_t> bits_;
};

/**
 * The certified map, certified on demand.  free() decides a node the first
 * time it is asked, with exactly the tests build_cspace_map makes for it (the
 * per-link grids, then the link-3 block tree from the node's top block down
 * to the first block that decides it), and keeps the answer; so every answer
 * equals the bit of the full map built with the same options.  Blocks of the
 * tree tested on the way are kept too, so a neighbour costs at most one new
 * leaf test.  A search that touches a few thousand nodes pays for those, not
 * for the whole grid (the first question is answered in milliseconds).
 *
 * Not thread-safe: one search at a time.  Memory: two bits per node, the
 * per-link grids (one byte per (alpha, sigma) and per (sigma, eta)) and the
 * undecided blocks met so far.
 */
class LazyCSpaceMap {
public:
    /** @throws std::invalid_argument on a bad spacing (as JointGrid::make). */
    LazyCSpaceMap(const ArmModel& arm, const ObstacleSet& obs, const MapOptions& opt);
    /**
     * Incremental re-certification: the map for `now` (same arm and options
     * as `before`, whose answers it takes over; `before` is left empty).  A
     * node asked here is answered from `before` -- per-link grid entries,
     * tested link-3 blocks, the node's own cell -- wherever the shapes the two
     * sets differ by (`changed`: the shapes added plus the shapes removed)
     * cannot affect the answer, decided with the certificate's own Lipschitz
     * bound: the changed shapes alone must pass the test (the box's
     * certified clearance radius does not reach them; for a cell, in every
     * sub-cell too).  Everything else is certified again, so every answer
     * equals that of a fresh map for `now` (tests/host_sim/test_incremental_map).
     * `changed` must hold at least the difference; more only forgets more.
     * One step back: answers `before` took over from its own predecessor
     * and never used are not carried further.
     */
    LazyCSpaceMap(LazyCSpaceMap&& before, const ObstacleSet& now, const ObstacleSet& changed);
    /** Node answers (own cells) taken over from `before` so far (0 for a fresh map). */
    size_t carried_nodes() const;
    ~LazyCSpaceMap();
    LazyCSpaceMap(const LazyCSpaceMap&) = delete;
    LazyCSpaceMap& operator=(const LazyCSpaceMap&) = delete;

    const JointGrid& grid() const;
    /** Free bit of node (ia, is, ie), certified now if never asked before. */
    bool free(int ia, int is, int ie);
    bool free(size_t idx) {
        int c[3];
        grid().coords(idx, c);
        return free(c[0], c[1], c[2]);
    }
    /** The same bit positions as CSpaceMap::bit_of (searches step by constant offsets). */
    size_t bit_of(int ia, int is, int ie) const;
    bool free_bit(size_t b);

    /** Nodes decided so far, free ones among them, link-3 box tests made. */
    size_t decided_nodes() const;
    size_t free_nodes() const;
    size_t link3_evaluations() const;
    /** Bytes held: the two bit arrays, the per-link grids, the kept blocks. */
    size_t bytes() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/**
 * Certified map (see file comment).  Deterministic: the same input gives the
 * same bits for any thread count.
 */
CSpaceMap build_cspace_map(const ArmModel& arm, const ObstacleSet& obs, const MapOptions& opt,
                           MapStats* stats = nullptr);

/**
 * Thesis method 2 (ch. 6.1.2-6.1.3), for comparison only.  Every obstacle
 * point P is mapped through inverse kinematics: link 1 when P lies in the
 * plane of link 1 within l1 of the base; link 2 for alpha = atan2(P) and
 * alpha + pi when |P - P1| <= l2 (all eta); link 3 for sample lengths t in
 * (0, l3] as the tip of a two-link arm (l2, t), elbow up and down.  The node
 * nearest to each solution is blocked; the blocked set is then grown in joint
 * space by the margin (joint terms plus the metric terms and the link radius
 * converted to angle at full reach).
 *
 * OPTIMISTIC: only configurations where a sampled point of a link's centre
 * line coincides with an obstacle sample are found, and only the node they
 * round to is marked; the sweep of a link between nodes and the rest of each
 * cell are never examined, so a free node's cell (and the straight step to a
 * free neighbour) can contain colliding configurations.  Tests demonstrate it.
 *
 * @param points obstacle surface samples (e.g. lidar_sample of the shapes).
 */
CSpaceMap build_cspace_map_method2(const ArmModel& arm, const std::vector<Vec3>& points,
                                   const MapOptions& opt, MapStats* stats = nullptr);

}  // namespace armsim
