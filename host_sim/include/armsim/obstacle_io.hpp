/**
 * @file obstacle_io.hpp
 * @brief Loading obstacles: the scenario "obstacles" JSON array, Wavefront
 *        OBJ meshes and the thesis's n x 9 corner matrix (eq. 6.6).
 *
 * Every loader validates fully before returning and throws
 * std::runtime_error naming the file, the field (a JSON path such as
 * obstacles[2].radius, or an OBJ line number) and the reason, with the
 * offending value; nothing partial is returned.
 *
 * JSON elements of the "obstacles" array (lengths in metres, base frame):
 *
 *     {"type": "sphere", "centre": [x, y, z], "radius": r}              r > 0
 *     {"type": "box", "min": [x, y, z], "max": [x, y, z]}               min <= max
 *     {"type": "mesh", "obj": "meshes/rock.obj"}                        relative to base_dir
 *     {"type": "mesh", "corners": [[xa,ya,za, xb,yb,zb, xc,yc,zc], ...]}  thesis eq. 6.6
 *     {"type": "points", "points": [[x, y, z], ...]}
 *     {"type": "points", "lidar": {"of": "all" | k | [k, ...],
 *                                  "spacing_m": 0.003, "noise_m": 0, "seed": 1,
 *                                  "sensor": [0, 0, 0], "keep_shapes": false}}
 *
 * Optional on every element: "name" (a string, for people).  Optional on a
 * mesh: "scale" (number > 0, default 1) and "offset" ([x, y, z], default 0),
 * applied as p' = scale * p + offset to every vertex (OBJ files are often in
 * other units or centred on their own origin).  Unknown fields are errors
 * (a misspelt "center" must not silently become a default).
 *
 * A "lidar" element replaces shapes by what the simulated LIDAR of lidar.hpp
 * sees of them: "of" names the shape elements by their index in this array
 * ("all" = every element that is not itself a points element); spacing_m > 0
 * (default 0.003), noise_m >= 0 is the s.d. of Gaussian range noise along
 * the ray from "sensor" (default 0, ideal), seed seeds that noise.  The
 * sampled shapes are then left out of the planner's set unless
 * "keep_shapes" is true; they always stay in the ground truth (see
 * ObstacleScene), which is what the independent checker must use.
 */
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/obstacles.hpp"

namespace armsim {

/** The two views of a scenario's obstacles. */
struct ObstacleScene {
    /// What the planner is given: shapes, explicit points and LIDAR returns,
    /// minus shapes that a lidar element replaced (keep_shapes = false).
    ObstacleSet planner;
    /// The real world: every shape and every explicit point cloud, without
    /// the LIDAR returns.  Certify paths against this set.
    ObstacleSet truth;
};

/**
 * Parse the "obstacles" JSON array of a scenario (format in the file comment
 * and docs/obstacles.md; the rest of a scenario in docs/scenarios.md) into
 * both views.
 * @param arr       the array itself (the value of the scenario's "obstacles")
 * @param file      the scenario file name, used only in error messages
 * @param base_dir  directory that relative OBJ paths are resolved against
 * @throws std::runtime_error "FILE: obstacles[3].radius: must be > 0, got -0.3"
 *         for an unknown type or field, a missing field, a wrong JSON type,
 *         NaN or infinity, radius <= 0, box min > max, an empty mesh, a
 *         corner row without exactly 9 numbers, an OBJ file that cannot be
 *         read or parsed (its own file:line message is included), a lidar
 *         "of" index out of range or naming a points element.
 */
ObstacleScene obstacle_scene_from_json(const nlohmann::json& arr, const std::string& file,
                                       const std::string& base_dir);

/** The planner's view of obstacle_scene_from_json (same validation). */
ObstacleSet obstacles_from_json(const nlohmann::json& arr, const std::string& file,
                                const std::string& base_dir);

/**
 * Load a Wavefront OBJ file as a triangle mesh.  Reads "v x y z [w]" (w is
 * ignored) and "f" faces with vertex references in the forms i, i/t, i//n and
 * i/t/n; negative indices count back from the last vertex defined so far
 * (-1 = the latest); polygons of more than three vertices are split into a
 * fan from their first vertex.  Comments (#), blank lines, line
 * continuations (trailing backslash) and the statements vt, vn, vp, g, o, s,
 * usemtl, mtllib, l and p are accepted and ignored; any other statement is an
 * error, because free-form geometry would otherwise be silently lost.
 * @throws std::runtime_error "PATH:LINE: reason" for a file that cannot be
 *         opened, a malformed or non-finite number, a face with fewer than
 *         three vertices, an index of 0 or out of range, an unsupported
 *         statement; "PATH: no faces" for a file without faces.
 */
Mesh load_obj(const std::string& path);

/**
 * Mesh from the thesis's n x 9 corner matrix (eq. 6.6): one row per
 * triangle, (xa, ya, za, xb, yb, zb, xc, yc, zc).
 * @throws std::runtime_error "corners row 4: non-finite value" or
 *         "corners: empty" when there are no rows.
 */
Mesh mesh_from_corners(const std::vector<std::array<double, 9>>& rows);

}  // namespace armsim
