/**
 * @file osmesa_renderer.hpp
 * @brief Offscreen OpenGL rendering with OSMesa (software, no X server).
 *
 * One Renderer owns one OSMesa context and a framebuffer large enough for the
 * biggest supersampled image it is asked for.  A RenderScene is a list of
 * triangle batches (opaque or transparent, shadow-casting or not), a point
 * cloud, a ground plane and a background gradient; render() draws it from a
 * Camera into an RGB Image, supersampled by `ss` in each direction and box
 * filtered down (the antialiasing).
 *
 * Drawing order: background gradient, ground (procedural grid, stencil 1),
 * planar projected shadows (each ground pixel darkened at most once via the
 * stencil), opaque batches and points, then transparent batches back to front
 * (far side first, then near side, so a sphere's own faces blend in order).
 *
 * Link with -lOSMesa only: libOSMesa carries its own GL entry points, and
 * adding -lGL binds them to the GLX library instead, which fails offscreen.
 */
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera.hpp"
#include "image.hpp"
#include "mesh_builder.hpp"

namespace render {

/** One batch of triangles and how to draw it. */
struct DrawItem {
    TriBatch tris;
    bool transparent = false;    ///< blended, depth not written, sorted back to front
    bool casts_shadow = true;
    bool two_sided_lighting = true;
    bool sort_triangles = false; ///< transparent: sort its triangles far to near each frame (voxels)
    float xray_alpha = 0.0f;     ///< > 0: drawn once more at the end, ignoring depth, at this opacity
    Vec3 centroid{0, 0, 0};      ///< sort key for transparent items
};

/** Points drawn as round-ish dots of size_px (output pixels). */
struct PointCloud {
    std::vector<float> pos;      ///< xyz per point
    std::vector<float> colour;   ///< rgba per point
    float size_px = 2.0f;
};

/** Everything one frame shows. */
struct RenderScene {
    std::vector<DrawItem> items;
    PointCloud points;
    bool ground = true;
    double ground_z = -0.6;          ///< plane height (m)
    Vec3 ground_centre{0, 0, 0};     ///< fades out radially from here
    double ground_radius = 2.0;      ///< m
    double grid_minor_m = 0.1;
    double grid_major_m = 0.5;
    Rgba bg_top = hex(0xf4f6f9);
    Rgba bg_bottom = hex(0xd5dbe3);
    Rgba ground_colour = hex(0xeceae4);
    Vec3 shadow_light{0.12, -0.18, 1.0};  ///< direction towards the shadow light
    float shadow_strength = 0.22f;
};

namespace detail {

inline const char* kVertexShader = R"(
#version 120
uniform mat4 u_vp;
uniform mat4 u_model;
varying vec3 v_pos;
varying vec3 v_nrm;
varying vec4 v_col;
varying vec3 v_lin;
void main() {
    vec4 w = u_model * gl_Vertex;
    v_pos = w.xyz / w.w;
    v_nrm = gl_Normal;
    v_col = gl_Color;
    v_lin = pow(gl_Color.rgb, vec3(2.2));
    gl_Position = u_vp * w;
}
)";

// Lighting in linear light (colours arrive sRGB-encoded): a warm key light,
// a cool fill, a sky/ground hemisphere ambient and a Blinn-Phong highlight.
// Mode 3 (transparent) raises alpha towards the silhouette so a translucent
// sphere reads as a solid with a clear outline.
inline const char* kFragmentShader = R"(
#version 120
uniform int u_mode;       // 0 lit, 1 flat u_flat, 2 ground grid, 3 lit translucent, 4 unlit
uniform int u_two_sided;
uniform vec3 u_eye;
uniform vec3 u_key;
uniform vec3 u_fill;
uniform vec4 u_flat;
uniform vec3 u_gcentre;
uniform float u_gradius;
uniform float u_gminor;
uniform float u_gmajor;
uniform int u_ortho;
uniform vec3 u_viewdir;
uniform float u_alpha_scale;
varying vec3 v_pos;
varying vec3 v_nrm;
varying vec4 v_col;
varying vec3 v_lin;   // v_col.rgb in linear light, converted per vertex
vec3 to_srgb(vec3 c) { return pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)); }
float grid_line(vec2 p, float step, float width_px) {
    vec2 g = abs(fract(p / step - 0.5) - 0.5) * step;
    vec2 w = fwidth(p) * width_px;
    vec2 l = 1.0 - smoothstep(vec2(0.0), w, g);
    return max(l.x, l.y);
}
void main() {
    if (u_mode == 1) { gl_FragColor = u_flat; return; }
    if (u_mode == 4) { gl_FragColor = v_col; return; }
    vec3 base = v_lin;
    if (u_mode == 2) {
        float minor = grid_line(v_pos.xy, u_gminor, 1.0);
        float major = grid_line(v_pos.xy, u_gmajor, 1.6);
        vec3 c = base;
        c = mix(c, c * 0.80, minor);
        c = mix(c, c * 0.62, major);
        float r = length(v_pos.xy - u_gcentre.xy) / u_gradius;
        float a = 1.0 - smoothstep(0.55, 1.0, r);
        gl_FragColor = vec4(to_srgb(c), a);
        return;
    }
    vec3 n = normalize(v_nrm);
    vec3 v = u_ortho == 1 ? -u_viewdir : normalize(u_eye - v_pos);
    float facing = dot(n, v);
    if (facing < 0.0 && u_two_sided == 1) { n = -n; facing = -facing; }
    float d1 = max(dot(n, u_key), 0.0);
    float d2 = max(dot(n, u_fill), 0.0);
    vec3 h = normalize(u_key + v);
    float s = pow(max(dot(n, h), 0.0), 64.0);
    float hemi = 0.5 + 0.5 * n.z;
    vec3 amb = mix(vec3(0.30, 0.28, 0.26), vec3(0.62, 0.68, 0.78), hemi);
    vec3 c = base * (0.42 * amb + 0.78 * d1 * vec3(1.0, 0.96, 0.90) + 0.22 * d2 * vec3(0.80, 0.88, 1.0))
             + vec3(0.30) * s;
    float a = v_col.a;
    if (u_mode == 3) {
        float rim = pow(1.0 - abs(facing), 2.5);
        a = a + (1.0 - a) * rim * 0.75;
        c = mix(c, base * 0.55, rim * 0.5);
    }
    gl_FragColor = vec4(to_srgb(c), a * u_alpha_scale);
}
)";

inline GLuint compile(GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        throw std::runtime_error(std::string("render: shader compile failed: ") + log);
    }
    return s;
}

inline void upload(GLint loc, const Mat4& m) {
    float f[16];
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) f[c * 4 + r] = static_cast<float>(m(r, c));
    glUniformMatrix4fv(loc, 1, GL_FALSE, f);
}

inline void uniform3(GLint loc, const Vec3& v) {
    glUniform3f(loc, static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
}

}  // namespace detail

/** An OSMesa context with a private RGBA framebuffer. Not copyable. */
class Renderer {
public:
    /** @param max_w,max_h largest supersampled framebuffer this renderer will use. */
    Renderer(int max_w, int max_h) : max_w_(max_w), max_h_(max_h) {
        const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8,
                               OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
        ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
        if (!ctx_) ctx_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
        if (!ctx_) throw std::runtime_error("render: OSMesaCreateContext failed");
        buffer_.assign(static_cast<size_t>(max_w) * max_h * 4, 0);
        if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, max_w, max_h)) {
            OSMesaDestroyContext(ctx_);
            throw std::runtime_error("render: OSMesaMakeCurrent failed");
        }
        GLint dims[2] = {0, 0};
        glGetIntegerv(GL_MAX_VIEWPORT_DIMS, dims);
        if (dims[0] < max_w || dims[1] < max_h) {
            OSMesaDestroyContext(ctx_);
            throw std::runtime_error("render: framebuffer " + std::to_string(max_w) + "x" + std::to_string(max_h) +
                                     " exceeds the GL maximum " + std::to_string(dims[0]) + "x" +
                                     std::to_string(dims[1]));
        }
        const GLuint vs = detail::compile(GL_VERTEX_SHADER, detail::kVertexShader);
        const GLuint fs = detail::compile(GL_FRAGMENT_SHADER, detail::kFragmentShader);
        prog_ = glCreateProgram();
        glAttachShader(prog_, vs);
        glAttachShader(prog_, fs);
        glLinkProgram(prog_);
        GLint ok = 0;
        glGetProgramiv(prog_, GL_LINK_STATUS, &ok);
        if (!ok) throw std::runtime_error("render: shader link failed");
    }
    ~Renderer() {
        if (ctx_) OSMesaDestroyContext(ctx_);
    }
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    /** GL_RENDERER string of the context (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"). */
    std::string gl_renderer() const {
        const GLubyte* s = glGetString(GL_RENDERER);
        return s ? reinterpret_cast<const char*>(s) : "?";
    }

    /**
     * Render the scene at w x h output pixels, supersampled ss x ss.
     * @throws std::runtime_error if (w*ss, h*ss) exceeds the framebuffer.
     */
    Image render(const RenderScene& scene, const Camera& cam, int w, int h, int ss) {
        const int W = w * ss, H = h * ss;
        if (W > max_w_ || H > max_h_)
            throw std::runtime_error("render: " + std::to_string(W) + "x" + std::to_string(H) +
                                     " exceeds the framebuffer " + std::to_string(max_w_) + "x" +
                                     std::to_string(max_h_));
        glViewport(0, 0, W, H);
        glDisable(GL_SCISSOR_TEST);
        glClearColor(1, 1, 1, 1);
        glClearStencil(0);
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
        glUseProgram(prog_);

        const double aspect = static_cast<double>(w) / h;
        const Mat4 vp = projection_matrix(cam, aspect) * view_matrix(cam);
        draw_background(scene);
        set_common_uniforms(cam, vp);
        if (scene.ground) draw_ground_and_shadows(scene);

        // Opaque geometry.
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LEQUAL);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
        glUniform1i(loc("u_mode"), 0);
        for (const auto& it : scene.items)
            if (!it.transparent) draw_batch(it);
        glDisable(GL_CULL_FACE);
        draw_points(scene.points, ss);

        // Transparent geometry, far to near, depth-tested but not written.
        std::vector<size_t> order;
        for (size_t i = 0; i < scene.items.size(); ++i)
            if (scene.items[i].transparent) order.push_back(i);
        std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
            return (scene.items[a].centroid - cam.eye).squaredNorm() > (scene.items[b].centroid - cam.eye).squaredNorm();
        });
        glEnable(GL_BLEND);
        glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        glDepthMask(GL_FALSE);
        glUniform1i(loc("u_mode"), 3);
        glEnable(GL_CULL_FACE);
        for (size_t i : order) {
            const DrawItem& it = scene.items[i];
            if (it.sort_triangles) {
                glDisable(GL_CULL_FACE);
                draw_sorted(it, cam);
                glEnable(GL_CULL_FACE);
                continue;
            }
            glCullFace(GL_FRONT);
            draw_batch(it);
            glCullFace(GL_BACK);
            draw_batch(it);
        }
        glDisable(GL_CULL_FACE);

        // X-ray pass: items that must stay visible behind translucent
        // geometry (paths inside C-space obstacles) are drawn again on top.
        glDisable(GL_DEPTH_TEST);
        glUniform1i(loc("u_mode"), 0);
        for (const auto& it : scene.items) {
            if (it.xray_alpha <= 0.0f) continue;
            glUniform1f(loc("u_alpha_scale"), it.xray_alpha);
            draw_batch(it);
        }
        glUniform1f(loc("u_alpha_scale"), 1.0f);
        glEnable(GL_DEPTH_TEST);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
        glFinish();

        // OSMesa renders into buffer_ with rows of max_w_ pixels; gather the
        // W x H corner.
        readback_.resize(static_cast<size_t>(W) * H * 4);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, readback_.data());
        return downscale_rgba_bottom_up(readback_, w, h, ss);
    }

private:
    GLint loc(const char* name) const { return glGetUniformLocation(prog_, name); }

    void set_common_uniforms(const Camera& cam, const Mat4& vp) {
        detail::upload(loc("u_vp"), vp);
        detail::upload(loc("u_model"), Mat4::Identity());
        detail::uniform3(loc("u_eye"), cam.eye);
        const Vec3 f = (cam.target - cam.eye).normalized();
        detail::uniform3(loc("u_viewdir"), f);
        glUniform1i(loc("u_ortho"), cam.ortho ? 1 : 0);
        // Key light over the viewer's left shoulder, fill from the right:
        // fixed relative to the camera so every view is lit the same way.
        const Vec3 right = f.cross(cam.up).normalized();
        const Vec3 up = right.cross(f);
        detail::uniform3(loc("u_key"), (-f * 0.9 - right * 0.55 + up * 0.95 + Vec3(0, 0, 0.4)).normalized());
        detail::uniform3(loc("u_fill"), (-f * 0.6 + right * 0.9 + up * 0.1).normalized());
        glUniform1i(loc("u_two_sided"), 1);
        glUniform1f(loc("u_alpha_scale"), 1.0f);
    }

    void draw_background(const RenderScene& s) {
        // A full-screen quad in clip space: identity matrices for the pass.
        detail::upload(loc("u_vp"), Mat4::Identity());
        glDisable(GL_DEPTH_TEST);
        glDisable(GL_CULL_FACE);
        glUniform1i(loc("u_mode"), 4);
        const float pos[] = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, -1, 0, 1, 1, 0, -1, 1, 0};
        const Rgba b = s.bg_bottom, t = s.bg_top;
        const float col[] = {b.r, b.g, b.b, 1, b.r, b.g, b.b, 1, t.r, t.g, t.b, 1,
                             b.r, b.g, b.b, 1, t.r, t.g, t.b, 1, t.r, t.g, t.b, 1};
        const float nrm[18] = {0};
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glEnableClientState(GL_COLOR_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, pos);
        glNormalPointer(GL_FLOAT, 0, nrm);
        glColorPointer(4, GL_FLOAT, 0, col);
        glDrawArrays(GL_TRIANGLES, 0, 6);
    }

    void draw_ground_and_shadows(const RenderScene& s) {
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LEQUAL);
        glEnable(GL_BLEND);
        glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        glEnable(GL_STENCIL_TEST);
        glStencilFunc(GL_ALWAYS, 1, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
        glUniform1i(loc("u_mode"), 2);
        detail::uniform3(loc("u_gcentre"), s.ground_centre);
        glUniform1f(loc("u_gradius"), static_cast<float>(s.ground_radius));
        glUniform1f(loc("u_gminor"), static_cast<float>(s.grid_minor_m));
        glUniform1f(loc("u_gmajor"), static_cast<float>(s.grid_major_m));
        TriBatch g;
        const double R = s.ground_radius, z = s.ground_z;
        const Vec3 c(s.ground_centre.x(), s.ground_centre.y(), z);
        const Vec3 n(0, 0, 1);
        g.tri(c + Vec3(-R, -R, 0), c + Vec3(R, -R, 0), c + Vec3(R, R, 0), n, n, n, s.ground_colour);
        g.tri(c + Vec3(-R, -R, 0), c + Vec3(R, R, 0), c + Vec3(-R, R, 0), n, n, n, s.ground_colour);
        // The ground writes no depth: it is the lowest thing in the scene,
        // and depth-free shadows then cannot z-fight with it.
        glDepthMask(GL_FALSE);
        draw_batch_raw(g);

        // Planar projection onto z = ground along the shadow light (a
        // directional light L): p' = p - L (p.z - z) / L.z.
        const Vec3 L = s.shadow_light.normalized();
        Mat4 S = Mat4::Identity();
        S(0, 2) = -L.x() / L.z();
        S(0, 3) = L.x() * z / L.z();
        S(1, 2) = -L.y() / L.z();
        S(1, 3) = L.y() * z / L.z();
        S(2, 2) = 0.0;
        S(2, 3) = z;
        detail::upload(loc("u_model"), S);
        glUniform1i(loc("u_mode"), 1);
        glUniform4f(loc("u_flat"), 0.10f, 0.11f, 0.14f, s.shadow_strength);
        glDisable(GL_DEPTH_TEST);
        glStencilFunc(GL_EQUAL, 1, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
        for (const auto& it : s.items)
            if (it.casts_shadow) draw_batch_raw(it.tris);
        detail::upload(loc("u_model"), Mat4::Identity());
        glDisable(GL_STENCIL_TEST);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
    }

    void draw_batch(const DrawItem& it) {
        glUniform1i(loc("u_two_sided"), it.two_sided_lighting ? 1 : 0);
        draw_batch_raw(it.tris);
    }

    void draw_batch_raw(const TriBatch& b) {
        if (b.empty()) return;
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glEnableClientState(GL_COLOR_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, b.pos.data());
        glNormalPointer(GL_FLOAT, 0, b.normal.data());
        glColorPointer(4, GL_FLOAT, 0, b.colour.data());
        glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(b.vertex_count()));
    }

    // Triangles far to near by centroid distance from the eye: exact for
    // non-intersecting faces such as voxel boundaries.
    void draw_sorted(const DrawItem& it, const Camera& cam) {
        const size_t nt = it.tris.vertex_count() / 3;
        if (nt == 0) return;
        std::vector<float> key(nt);
        const float ex = static_cast<float>(cam.eye.x()), ey = static_cast<float>(cam.eye.y()),
                    ez = static_cast<float>(cam.eye.z());
        const Vec3 f = (cam.target - cam.eye).normalized();
        const float fx = static_cast<float>(f.x()), fy = static_cast<float>(f.y()), fz = static_cast<float>(f.z());
        const float* p = it.tris.pos.data();
        for (size_t t = 0; t < nt; ++t) {
            const float* v = p + t * 9;
            const float cx = (v[0] + v[3] + v[6]) / 3.0f - ex, cy = (v[1] + v[4] + v[7]) / 3.0f - ey,
                        cz = (v[2] + v[5] + v[8]) / 3.0f - ez;
            key[t] = cam.ortho ? cx * fx + cy * fy + cz * fz : cx * cx + cy * cy + cz * cz;
        }
        std::vector<uint32_t> tri(nt);
        std::iota(tri.begin(), tri.end(), 0u);
        std::stable_sort(tri.begin(), tri.end(), [&](uint32_t a, uint32_t b) { return key[a] > key[b]; });
        std::vector<uint32_t> idx;
        idx.reserve(nt * 3);
        for (uint32_t t : tri) idx.insert(idx.end(), {t * 3, t * 3 + 1, t * 3 + 2});
        glUniform1i(loc("u_two_sided"), 1);
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glEnableClientState(GL_COLOR_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, it.tris.pos.data());
        glNormalPointer(GL_FLOAT, 0, it.tris.normal.data());
        glColorPointer(4, GL_FLOAT, 0, it.tris.colour.data());
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(idx.size()), GL_UNSIGNED_INT, idx.data());
    }

    void draw_points(const PointCloud& pc, int ss) {
        if (pc.pos.empty()) return;
        glUniform1i(loc("u_mode"), 4);
        glPointSize(std::max(1.0f, pc.size_px * ss));
        glEnableClientState(GL_VERTEX_ARRAY);
        glDisableClientState(GL_NORMAL_ARRAY);
        glEnableClientState(GL_COLOR_ARRAY);
        glVertexPointer(3, GL_FLOAT, 0, pc.pos.data());
        glColorPointer(4, GL_FLOAT, 0, pc.colour.data());
        glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(pc.pos.size() / 3));
        glEnableClientState(GL_NORMAL_ARRAY);
    }

    OSMesaContext ctx_ = nullptr;
    int max_w_, max_h_;
    std::vector<uint8_t> buffer_;
    std::vector<uint8_t> readback_;  // reused: a fresh 10 MB buffer per frame cost page faults
    GLuint prog_ = 0;
};

}  // namespace render
