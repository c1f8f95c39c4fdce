// gl_reference.cpp: clraster-gl-reference, the OpenGL half of the benchmark (scripts/bench).
//
// Renders a scene exactly as ../shared/CONVENTIONS.md defines the reference image (auto-fit or
// fixed synthetic camera, headlight, metallic-roughness -> Blinn-Phong, trilinear sRGB textures with
// the CPU-built mip chain, per-fragment Phong, sRGB encoded in the shader) through whatever OpenGL
// driver EGL's surfaceless platform gives, meant to be Mesa's llvmpipe (scripts/bench forces it with
// LIBGL_ALWAYS_SOFTWARE), and times frames the way clraster's `render --frames N --stats` does: one
// warm-up frame, then N frames of clear + draws + glFinish on a steady clock. Scenes, cameras and
// the material mapping come from clraster_lib, so both renderers start from the same numbers.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "output/image_output.h"
#include "pipeline/renderer.h"
#include "scene/camera.h"
#include "scene/gltf_loader.h"
#include "scene/posed_geometry.h"
#include "scene/scene.h"
#include "scene/synthetic_scenes.h"
#include "scene/textures.h"

namespace {

using clr::Error;
using Clock = std::chrono::steady_clock;

const char* kUsage =
    "usage: clraster-gl-reference SCENE -o OUT.png [options]\n"
    "       clraster-gl-reference --synthetic SPEC -o OUT.png [options]\n"
    "\n"
    "Renders the CONVENTIONS.md reference image of a scene with OpenGL through EGL's surfaceless\n"
    "platform (Mesa's llvmpipe when LIBGL_ALWAYS_SOFTWARE=1; threads from LP_NUM_THREADS), with\n"
    "the auto-fit camera (or a synthetic scene's fixed camera) and the headlight.\n"
    "\n"
    "  SCENE                 .gltf or .glb file\n"
    "  --synthetic SPEC      sphere:N[:tex], quads:L[:tex] (CONVENTIONS.md)\n"
    "  -o, --output OUT      8-bit sRGB image (.png .tif .bmp .tga .jpg)\n"
    "  --width W --height H  image size in pixels (default 1024 x 768)\n"
    "  --frames N            timed frames after one warm-up frame (default 1)\n"
    "  --stats [json]        frame time (median, min) and upload, compile, readback times;\n"
    "                        json: one JSON object with clraster's --stats json field names\n";

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double median(std::vector<double> values) {
    if (values.empty()) return 0.0;
    std::sort(values.begin(), values.end());
    size_t mid = values.size() / 2;
    return values.size() % 2 ? values[mid] : (values[mid - 1] + values[mid]) / 2.0;
}

std::string json_escape(const std::string& text) {
    std::string out;
    for (char ch : text) {
        if (ch == '"' || ch == '\\') {
            out += '\\';
            out += ch;
        } else if (static_cast<unsigned char>(ch) < 0x20) {
            char code[8];
            std::snprintf(code, sizeof code, "\\u%04x", ch);
            out += code;
        } else {
            out += ch;
        }
    }
    return out;
}

struct Options {
    std::string scene_path, synthetic, output;
    int width = 1024, height = 768, frames = 1;
    bool stats = false, stats_json = false, help = false;
};

int parse_int(const std::string& text, const std::string& option, int lo, int hi) {
    char* end = nullptr;
    long value = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || value < lo || value > hi)
        throw Error(option + " '" + text + "': expected an integer from " + std::to_string(lo) + " to " +
                    std::to_string(hi));
    return static_cast<int>(value);
}

Options parse_options(int argc, char** argv) {
    Options options;
    for (int i = 1; i < argc; ++i) {
        std::string arg = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw Error(arg + ": missing value");
            return argv[++i];
        };
        if (arg == "-h" || arg == "--help") {
            options.help = true;
        } else if (arg == "-o" || arg == "--output") {
            options.output = value();
        } else if (arg == "--synthetic") {
            options.synthetic = value();
        } else if (arg == "--width") {
            options.width = parse_int(value(), arg, 1, 16384);
        } else if (arg == "--height") {
            options.height = parse_int(value(), arg, 1, 16384);
        } else if (arg == "--frames") {
            options.frames = parse_int(value(), arg, 1, 100000);
        } else if (arg == "--stats") {
            options.stats = true;
            if (i + 1 < argc && std::string(argv[i + 1]) == "json") {
                options.stats_json = true;
                ++i;
            }
        } else if (!arg.empty() && arg[0] == '-') {
            throw Error(arg + ": unknown option (see --help)");
        } else if (options.scene_path.empty()) {
            options.scene_path = arg;
        } else {
            throw Error(arg + ": more than one scene given");
        }
    }
    if (options.help) return options;
    if (options.scene_path.empty() == options.synthetic.empty())
        throw Error("give exactly one of SCENE and --synthetic SPEC");
    if (options.output.empty()) throw Error("no output file (-o OUT)");
    if (clr::encoding_for_path(options.output) != clr::ImageEncoding::Srgb8)
        throw Error(options.output + ": the reference writes 8-bit sRGB images only");
    clr::check_output_path(options.output);
    return options;
}

// ---------------------------------------------------------------------------------------------
// EGL: a desktop OpenGL 3.3 core context on Mesa's surfaceless platform, current without any
// surface (the frame buffer is an FBO), so no window system or GPU is needed.

bool has_extension(const char* list, const char* name) {
    if (!list) return false;
    std::istringstream words(list);
    std::string word;
    while (words >> word)
        if (word == name) return true;
    return false;
}

class EglContext {
  public:
    EglContext() {
        const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        if (!has_extension(client_extensions, "EGL_MESA_platform_surfaceless"))
            throw Error("EGL: EGL_MESA_platform_surfaceless is not available (Mesa's libegl-mesa0 needed)");
        auto get_platform_display =
            reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!get_platform_display) throw Error("EGL: eglGetPlatformDisplayEXT is not available");
        display_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        EGLint major = 0, minor = 0;
        if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, &major, &minor))
            throw Error("EGL: cannot initialise the surfaceless display (error " + egl_error() + ")");
        if (!has_extension(eglQueryString(display_, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context"))
            throw Error("EGL: EGL_KHR_surfaceless_context is not available");
        if (!eglBindAPI(EGL_OPENGL_API)) throw Error("EGL: desktop OpenGL is not available");
        // No surface is ever made, so no configuration is needed where the display allows that;
        // elsewhere any pbuffer configuration does (surfaceless offers no window configurations).
        EGLConfig config = EGL_NO_CONFIG_KHR;
        if (!has_extension(eglQueryString(display_, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
            const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                                EGL_OPENGL_BIT, EGL_NONE};
            EGLint config_count = 0;
            if (!eglChooseConfig(display_, config_attributes, &config, 1, &config_count) || config_count < 1)
                throw Error("EGL: no configuration supports desktop OpenGL");
        }
        const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                             3,
                                             EGL_CONTEXT_MINOR_VERSION,
                                             3,
                                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                             EGL_NONE};
        context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attributes);
        if (context_ == EGL_NO_CONTEXT)
            throw Error("EGL: cannot create an OpenGL 3.3 core context (error " + egl_error() + ")");
        if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
            throw Error("EGL: cannot make the context current (error " + egl_error() + ")");
    }
    ~EglContext() {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
        eglTerminate(display_);
    }
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

  private:
    static std::string egl_error() {
        char code[16];
        std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
        return code;
    }
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

void check_gl(const char* what) {
    GLenum error = glGetError();
    if (error != GL_NO_ERROR) {
        char code[16];
        std::snprintf(code, sizeof code, "0x%04x", error);
        throw Error(std::string("OpenGL: ") + what + " failed (error " + code + ")");
    }
}

// ---------------------------------------------------------------------------------------------
// Shaders. The vertex stage follows clraster's vertex_transform.cl: world = M * (p, 1), clip =
// view_proj * (world, 1) with view_proj = proj * view formed on the host, world normal = normal
// matrix * n (normalised per fragment, after interpolation). The fragment stage is CONVENTIONS.md's
// Phong term, clamped and sRGB-encoded; the RGBA8 target rounds to nearest on store.

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 texcoord;
uniform mat4 world;
uniform mat3 normal_matrix;
uniform mat4 view_proj;
out vec3 world_position;
out vec3 world_normal;
out vec2 uv;
void main() {
    world_position = (world * vec4(position, 1.0)).xyz;
    world_normal = normal_matrix * normal;
    uv = texcoord;
    gl_Position = view_proj * vec4(world_position, 1.0);
}
)";

const char* kFragmentShader = R"(#version 330 core
in vec3 world_position;
in vec3 world_normal;
in vec2 uv;
uniform vec4 base_color_factor;
uniform bool textured;
uniform sampler2D base_color_texture;
uniform bool alpha_mask;
uniform float alpha_cutoff;
uniform float specular;
uniform float shininess;
uniform vec3 eye;
uniform vec3 light_direction;
out vec4 color;
float srgb_encode(float c) {
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}
void main() {
    vec4 base = base_color_factor;
    if (textured) base *= texture(base_color_texture, uv);
    if (alpha_mask && base.a < alpha_cutoff) discard;
    vec3 n = normalize(world_normal);
    if (!gl_FrontFacing) n = -n;
    vec3 v = normalize(eye - world_position);
    vec3 h = normalize(light_direction + v);
    float ndl = dot(n, light_direction);
    float lit = 0.1 + max(ndl, 0.0);
    float highlight = ndl > 0.0 ? pow(max(dot(n, h), 0.0), shininess) : 0.0;
    vec3 linear = clamp(base.rgb * lit + specular * highlight, 0.0, 1.0);
    color = vec4(srgb_encode(linear.r), srgb_encode(linear.g), srgb_encode(linear.b), 1.0);
}
)";

GLuint compile_shader(GLenum kind, const char* source) {
    GLuint shader = glCreateShader(kind);
    glShaderSource(shader, 1, &source, nullptr);
    glCompileShader(shader);
    GLint ok = GL_FALSE;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096] = {};
        glGetShaderInfoLog(shader, sizeof log, nullptr, log);
        throw Error(std::string("OpenGL: ") + (kind == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                    " shader does not compile: " + log);
    }
    return shader;
}

struct Program {
    GLuint id = 0;
    GLint world, normal_matrix, view_proj, base_color_factor, textured, base_color_texture, alpha_mask,
        alpha_cutoff, specular, shininess, eye, light_direction;
};

Program build_program() {
    GLuint vertex = compile_shader(GL_VERTEX_SHADER, kVertexShader);
    GLuint fragment = compile_shader(GL_FRAGMENT_SHADER, kFragmentShader);
    Program p;
    p.id = glCreateProgram();
    glAttachShader(p.id, vertex);
    glAttachShader(p.id, fragment);
    glLinkProgram(p.id);
    GLint ok = GL_FALSE;
    glGetProgramiv(p.id, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096] = {};
        glGetProgramInfoLog(p.id, sizeof log, nullptr, log);
        throw Error(std::string("OpenGL: program does not link: ") + log);
    }
    glDeleteShader(vertex);
    glDeleteShader(fragment);
    auto uniform = [&](const char* name) { return glGetUniformLocation(p.id, name); };
    p.world = uniform("world");
    p.normal_matrix = uniform("normal_matrix");
    p.view_proj = uniform("view_proj");
    p.base_color_factor = uniform("base_color_factor");
    p.textured = uniform("textured");
    p.base_color_texture = uniform("base_color_texture");
    p.alpha_mask = uniform("alpha_mask");
    p.alpha_cutoff = uniform("alpha_cutoff");
    p.specular = uniform("specular");
    p.shininess = uniform("shininess");
    p.eye = uniform("eye");
    p.light_direction = uniform("light_direction");
    return p;
}

// ---------------------------------------------------------------------------------------------
// Scene upload: one vertex array per mesh, one texture per scene texture a drawn material samples,
// and per draw everything its uniforms need, worked out once so a frame only issues GL calls.

struct GpuMesh {
    GLuint vertex_array = 0;
    GLuint buffers[4] = {};  // positions, normals, texcoords, indices
    GLsizei index_count = 0;
    bool has_texcoords = false;
};

struct DrawCall {
    const GpuMesh* mesh;
    glm::mat4 world;
    glm::mat3 normal_matrix;
    bool mirrored;  // det(mat3(world)) < 0: front faces are clockwise (glTF)
    glm::vec4 base_color;
    GLuint texture;  // 0: none
    bool double_sided, alpha_mask;
    float alpha_cutoff, specular, shininess;
};

GLint gl_wrap(clr::WrapMode mode) {
    switch (mode) {
        case clr::WrapMode::ClampToEdge:
            return GL_CLAMP_TO_EDGE;
        case clr::WrapMode::MirroredRepeat:
            return GL_MIRRORED_REPEAT;
        default:
            return GL_REPEAT;
    }
}

class SceneUpload {
  public:
    explicit SceneUpload(const clr::Scene& scene) {
        meshes_.resize(scene.meshes.size());
        for (size_t m = 0; m < scene.meshes.size(); ++m) upload_mesh(scene.meshes[m], meshes_[m]);
        textures_.assign(scene.textures.size(), 0);
        for (const clr::Draw& draw : scene.draws) {
            const clr::Mesh& mesh = scene.meshes[size_t(draw.mesh)];
            if (mesh.indices.empty()) continue;
            const clr::Material material =
                mesh.material >= 0 ? scene.materials[size_t(mesh.material)] : clr::Material{};
            DrawCall call;
            call.mesh = &meshes_[size_t(draw.mesh)];
            call.world = draw.world;
            call.normal_matrix = glm::transpose(glm::inverse(glm::mat3(draw.world)));
            call.mirrored = glm::determinant(glm::mat3(draw.world)) < 0.0f;
            call.base_color = material.base_color;
            call.texture = 0;
            if (material.base_color_texture >= 0 && !mesh.texcoords.empty())
                call.texture = texture(scene, material.base_color_texture);
            call.double_sided = material.double_sided;
            call.alpha_mask = material.alpha_mode == clr::AlphaMode::Mask;
            call.alpha_cutoff = material.alpha_cutoff;
            call.specular = clr::specular_from_roughness(material.roughness);
            call.shininess = clr::shininess_from_roughness(material.roughness);
            draws_.push_back(call);
        }
        check_gl("scene upload");
    }
    ~SceneUpload() {
        for (GpuMesh& mesh : meshes_) {
            glDeleteBuffers(4, mesh.buffers);
            glDeleteVertexArrays(1, &mesh.vertex_array);
        }
        for (GLuint texture : textures_)
            if (texture) glDeleteTextures(1, &texture);
    }
    SceneUpload(const SceneUpload&) = delete;
    SceneUpload& operator=(const SceneUpload&) = delete;

    const std::vector<DrawCall>& draws() const { return draws_; }
    uint64_t bytes() const { return bytes_; }

  private:
    template <typename T>
    void buffer(GLenum target, GLuint id, const std::vector<T>& data) {
        glBindBuffer(target, id);
        glBufferData(target, GLsizeiptr(data.size() * sizeof(T)), data.data(), GL_STATIC_DRAW);
        bytes_ += data.size() * sizeof(T);
    }

    void upload_mesh(const clr::Mesh& mesh, GpuMesh& out) {
        glGenVertexArrays(1, &out.vertex_array);
        glGenBuffers(4, out.buffers);
        glBindVertexArray(out.vertex_array);
        buffer(GL_ARRAY_BUFFER, out.buffers[0], mesh.positions);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(0);
        buffer(GL_ARRAY_BUFFER, out.buffers[1], mesh.normals);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(1);
        out.has_texcoords = !mesh.texcoords.empty();
        if (out.has_texcoords) {
            buffer(GL_ARRAY_BUFFER, out.buffers[2], mesh.texcoords);
            glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
            glEnableVertexAttribArray(2);
        }
        buffer(GL_ELEMENT_ARRAY_BUFFER, out.buffers[3], mesh.indices);  // stays bound to the VAO
        out.index_count = GLsizei(mesh.indices.size());
        glBindVertexArray(0);
    }

    // The CONVENTIONS.md mip chain built on the CPU (never glGenerateMipmap), every level uploaded
    // as GL_SRGB8_ALPHA8 so the sampler decodes sRGB per texel before filtering; always trilinear,
    // whatever the glTF sampler's filters say.
    GLuint texture(const clr::Scene& scene, int index) {
        GLuint& id = textures_[size_t(index)];
        if (id) return id;
        const clr::Texture& source = scene.textures[size_t(index)];
        std::vector<clr::MipLevel> chain = clr::build_mip_chain(source, true);
        glGenTextures(1, &id);
        glBindTexture(GL_TEXTURE_2D, id);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        // Level rows go up top first, so t = 0 is the image's first row, as glTF's UVs expect.
        for (size_t level = 0; level < chain.size(); ++level) {
            glTexImage2D(GL_TEXTURE_2D, GLint(level), GL_SRGB8_ALPHA8, chain[level].width,
                         chain[level].height, 0, GL_RGBA, GL_UNSIGNED_BYTE, chain[level].rgba.data());
            bytes_ += chain[level].rgba.size();
        }
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, GLint(chain.size() - 1));
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, gl_wrap(source.wrap_s));
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, gl_wrap(source.wrap_t));
        return id;
    }

    std::vector<GpuMesh> meshes_;
    std::vector<GLuint> textures_;
    std::vector<DrawCall> draws_;
    uint64_t bytes_ = 0;
};

// The colour (RGBA8, not sRGB: the shader writes encoded values) and 32-bit float depth target.
class FrameBuffer {
  public:
    FrameBuffer(int width, int height) {
        glGenFramebuffers(1, &framebuffer_);
        glGenRenderbuffers(2, renderbuffers_);
        glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[0]);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
        glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[1]);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
        glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, renderbuffers_[0]);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, renderbuffers_[1]);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            throw Error("OpenGL: the " + std::to_string(width) + " x " + std::to_string(height) +
                        " RGBA8 + DEPTH32F frame buffer is incomplete");
        check_gl("frame buffer");
    }
    ~FrameBuffer() {
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glDeleteRenderbuffers(2, renderbuffers_);
        glDeleteFramebuffers(1, &framebuffer_);
    }
    FrameBuffer(const FrameBuffer&) = delete;
    FrameBuffer& operator=(const FrameBuffer&) = delete;

  private:
    GLuint framebuffer_ = 0;
    GLuint renderbuffers_[2] = {};
};

// Fixed state for every frame: depth GL_LESS against 1.0, no dithering or sRGB conversion on
// store, background sRGB byte 26 written raw.
void set_frame_state(const Program& program, const clr::View& view, int width, int height) {
    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glDisable(GL_DITHER);
    glDisable(GL_FRAMEBUFFER_SRGB);
    glDisable(GL_MULTISAMPLE);
    glCullFace(GL_BACK);
    const float background = 26.0f / 255.0f;
    glClearColor(background, background, background, 1.0f);
    glClearDepth(1.0);
    glUseProgram(program.id);
    glUniform1i(program.base_color_texture, 0);
    glActiveTexture(GL_TEXTURE0);
    glm::mat4 view_proj = view.proj * view.view;
    glUniformMatrix4fv(program.view_proj, 1, GL_FALSE, glm::value_ptr(view_proj));
    glUniform3fv(program.eye, 1, glm::value_ptr(view.eye));
    const glm::vec3 headlight = -view.forward;  // L = normalize(eye - target)
    glUniform3fv(program.light_direction, 1, glm::value_ptr(headlight));
}

// Clear and draw in the scene's draw order; the caller decides when to wait (glFinish).
void issue_frame(const Program& program, const std::vector<DrawCall>& draws) {
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    for (const DrawCall& d : draws) {
        glFrontFace(d.mirrored ? GL_CW : GL_CCW);
        if (d.double_sided)
            glDisable(GL_CULL_FACE);
        else
            glEnable(GL_CULL_FACE);
        glUniformMatrix4fv(program.world, 1, GL_FALSE, glm::value_ptr(d.world));
        glUniformMatrix3fv(program.normal_matrix, 1, GL_FALSE, glm::value_ptr(d.normal_matrix));
        glUniform4fv(program.base_color_factor, 1, glm::value_ptr(d.base_color));
        glUniform1i(program.textured, d.texture != 0);
        glBindTexture(GL_TEXTURE_2D, d.texture);
        glUniform1i(program.alpha_mask, d.alpha_mask);
        glUniform1f(program.alpha_cutoff, d.alpha_cutoff);
        glUniform1f(program.specular, d.specular);
        glUniform1f(program.shininess, d.shininess);
        glBindVertexArray(d.mesh->vertex_array);
        // A mesh without UVs never samples (textured is false); attribute 2 reads its default.
        glDrawElements(GL_TRIANGLES, d.mesh->index_count, GL_UNSIGNED_INT, nullptr);
    }
}

struct FrameTimes {
    double total_ms, draw_calls_ms, finish_ms;
};

FrameTimes timed_frame(const Program& program, const std::vector<DrawCall>& draws) {
    auto start = Clock::now();
    issue_frame(program, draws);
    auto issued = Clock::now();
    glFinish();
    auto done = Clock::now();
    auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
    return {ms(done - start), ms(issued - start), ms(done - issued)};
}

// Skins and morph targets baked into static world-space meshes, as CONVENTIONS.md's reference
// renders posed geometry: each posed draw gets its own copy with posed positions and normals
// (clraster's CPU pose, host/scene/posed_geometry.h) and an identity world matrix.
void bake_pose(clr::Scene& scene) {
    const size_t original_meshes = scene.meshes.size();
    for (clr::Draw& draw : scene.draws) {
        if (size_t(draw.mesh) >= original_meshes) continue;
        const clr::Mesh& source = scene.meshes[size_t(draw.mesh)];
        if (!clr::draw_is_skinned(source, draw) && source.morph_targets.empty()) continue;
        clr::Mesh baked = source;
        for (uint32_t v = 0; v < baked.positions.size(); ++v) {
            baked.positions[v] = clr::posed_position(source, draw, v);
            baked.normals[v] = clr::posed_normal(source, draw, v);
        }
        baked.joints[0].clear();
        baked.joints[1].clear();
        baked.weights[0].clear();
        baked.weights[1].clear();
        baked.morph_targets.clear();
        baked.default_weights.clear();
        draw.mesh = int(scene.meshes.size());
        draw.world = glm::mat4(1.0f);
        draw.joint_matrices.clear();
        draw.morph_weights.clear();
        scene.meshes.push_back(std::move(baked));
    }
}

int run(const Options& options) {
    const int w = options.width, h = options.height;
    clr::Scene scene = options.synthetic.empty() ? clr::load_gltf(options.scene_path)
                                                 : clr::make_synthetic_scene(options.synthetic, w, h);
    for (const std::string& warning : scene.warnings)
        std::cerr << "warning: " << scene.source << ": " << warning << "\n";
    clr::validate_scene(scene);  // the same checks clraster makes before it uploads
    bake_pose(scene);
    const clr::View view = clr::make_view(scene, clr::kAutoCamera, w, h);

    EglContext context;
    const std::string renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    GLint max_renderbuffer = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer);
    if (w > max_renderbuffer || h > max_renderbuffer)
        throw Error(renderer + ": frame buffers are limited to " + std::to_string(max_renderbuffer) +
                    " pixels");

    auto compile_start = Clock::now();
    Program program = build_program();
    const double compile_ms = ms_since(compile_start);

    // Upload as clraster counts it: from the loaded scene to data resident on the device, mip
    // chains included.
    auto upload_start = Clock::now();
    SceneUpload upload(scene);
    FrameBuffer frame_buffer(w, h);
    glFinish();
    const double upload_ms = ms_since(upload_start);

    set_frame_state(program, view, w, h);
    // Warm-up: llvmpipe compiles its shader and state variants on the first draws.
    const double warmup_ms = timed_frame(program, upload.draws()).total_ms;
    check_gl("warm-up frame");
    std::vector<double> frame_ms, draw_calls_ms, finish_ms;
    if (options.frames > 1 || options.stats) {
        for (int i = 0; i < options.frames; ++i) {
            FrameTimes t = timed_frame(program, upload.draws());
            frame_ms.push_back(t.total_ms);
            draw_calls_ms.push_back(t.draw_calls_ms);
            finish_ms.push_back(t.finish_ms);
        }
    }
    check_gl("frames");

    std::vector<uint8_t> window(size_t(w) * h * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    auto readback_start = Clock::now();
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, window.data());
    const double readback_ms = ms_since(readback_start);
    check_gl("read-back");
    // Window rows (bottom first) -> image rows (top first), alpha dropped.
    std::vector<uint8_t> rgb(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            std::memcpy(&rgb[(size_t(h - 1 - y) * w + x) * 3], &window[(size_t(y) * w + x) * 4], 3);
    clr::write_image_u8(options.output, w, h, 3, rgb.data());

    // What this renderer allocated: vertex, index and texture data plus the two render targets.
    const uint64_t device_bytes = upload.bytes() + uint64_t(w) * h * 8;
    const uint64_t triangles = scene.triangle_count();
    const char* threads = std::getenv("LP_NUM_THREADS");
    const double fmin = frame_ms.empty() ? 0.0 : *std::min_element(frame_ms.begin(), frame_ms.end());
    if (options.stats_json) {
        std::ostringstream j;
        j.precision(6);
        j << std::fixed;
        // "stages": llvmpipe runs vertex shading, clipping, setup and binning inside the draw
        // calls on this thread, and rasterisation and fragment shading on its LP_NUM_THREADS
        // threads when glFinish flushes the scene (earlier, overlapping, if the bins fill up).
        j << "{\"frame_ms_median\": " << median(frame_ms) << ", \"frame_ms_min\": " << fmin
          << ", \"frames\": " << frame_ms.size() << ", \"warmup_ms\": " << warmup_ms
          << ", \"compile_ms\": " << compile_ms << ", \"upload_ms\": " << upload_ms
          << ", \"readback_ms\": " << readback_ms
          << ", \"stages\": {\"draw_calls\": " << median(draw_calls_ms)
          << ", \"finish\": " << median(finish_ms) << "}, \"triangles\": " << triangles
          << ", \"width\": " << w << ", \"height\": " << h << ", \"device_bytes\": " << device_bytes
          << ", \"device\": \"" << json_escape(renderer) << "\", \"lp_num_threads\": \""
          << json_escape(threads ? threads : "") << "\"}\n";
        std::cout << j.str();
    } else if (options.stats) {
        std::printf("device       %s (LP_NUM_THREADS=%s)\n", renderer.c_str(), threads ? threads : "unset");
        std::printf("scene        %s: %llu triangles, %dx%d\n", scene.source.c_str(),
                    static_cast<unsigned long long>(triangles), w, h);
        std::printf("compile      %.2f ms (llvmpipe compiles its variants in the warm-up frame)\n",
                    compile_ms);
        std::printf("upload       %.2f ms\n", upload_ms);
        std::printf("warm-up      %.3f ms\n", warmup_ms);
        std::printf("  %-18s %9.3f ms (median)\n", "draw_calls", median(draw_calls_ms));
        std::printf("  %-18s %9.3f ms (median)\n", "finish", median(finish_ms));
        std::printf("frame        %.3f ms median, %.3f ms min over %zu frames\n", median(frame_ms), fmin,
                    frame_ms.size());
        std::printf("readback     %.2f ms\n", readback_ms);
    }
    glDeleteProgram(program.id);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        Options options = parse_options(argc, argv);
        if (options.help) {
            std::cout << kUsage;
            return 0;
        }
        return run(options);
    } catch (const std::exception& e) {
        std::cerr << "clraster-gl-reference: " << e.what() << "\n";
        return 1;
    }
}
