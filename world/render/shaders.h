// GLSL sources of the renderer (OpenGL 4.5 core).
#pragma once

namespace dt::shaders {

// Attributes: 0 pos, 1 normal, 2 uv, 3 rgba, 4 (semantic, material); per
// instance 5-8 model matrix columns, 9 tint (rgb) + emissive (a), 10 instance
// id, 11 the share of the sun's light (0 in the static scene's shadow).
// Everything that is constant over a face (faces are flat, the sun is a
// directional light) is computed per vertex; the fragment shader only shades
// what is shiny. Shadows are drawn afterwards as decals (kDecalVS).
constexpr const char* kSceneVS = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_rgba;
layout(location = 4) in uvec2 a_class;
layout(location = 5) in vec4 i_m0;
layout(location = 6) in vec4 i_m1;
layout(location = 7) in vec4 i_m2;
layout(location = 8) in vec4 i_m3;
layout(location = 9) in vec4 i_tint;
layout(location = 10) in uint i_instance;
layout(location = 11) in float i_sun;
uniform mat4 u_viewproj;
uniform vec3 u_cam_pos;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_colour;
uniform vec3 u_ambient;
uniform float u_fog_density;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_albedo;
out vec3 v_light;  // ambient + sun
out float v_fog;
flat out float v_emissive;
flat out uint v_sem;
flat out uint v_mat;
flat out uint v_inst;
void main() {
  mat4 model = mat4(i_m0, i_m1, i_m2, i_m3);
  vec4 w = model * vec4(a_pos, 1.0);
  vec3 n = normalize(mat3(model) * a_normal);
  v_world = w.xyz;
  v_normal = n;
  v_uv = a_uv;
  bool tint = all(greaterThan(a_rgba.rgb, vec3(0.98)));
  v_albedo = tint ? i_tint.rgb : a_rgba.rgb;
  v_emissive = i_tint.a;
  v_sem = a_class.x;
  v_mat = a_class.y;
  v_inst = i_instance;
  v_light = u_ambient * (0.65 + 0.35 * n.z) + u_sun_colour * (max(dot(n, u_sun_dir), 0.0) * i_sun);
  v_fog = 1.0 - exp(-u_fog_density * length(u_cam_pos - w.xyz));
  gl_Position = u_viewproj * w;
}
)";

// The scene fragment shader comes in variants picked by #define (see
// sceneFS()): FLAT for roads, sidewalks and ground, which have no windows or
// lamps; WET (FLAT only) adds wet asphalt and puddles. llvmpipe pays for
// every instruction on every pixel, so each surface runs only its own shading.
constexpr const char* kSceneFSBody = R"(
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_albedo;
in vec3 v_light;
in float v_fog;
flat in float v_emissive;
flat in uint v_sem;
flat in uint v_mat;
flat in uint v_inst;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out uint o_id;  // semantic class << 24 | instance id
uniform vec3 u_cam_pos;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_colour;
uniform vec3 u_sky_zenith;
uniform vec3 u_sky_horizon;
uniform vec3 u_fog_colour;
uniform float u_wet;
uniform float u_puddles;
const uint ROAD = 1u, FACADE = 2u, MARKING = 3u, FOLIAGE = 4u, LAMP = 5u, GLASS = 6u;
float cellHash(vec2 p) {
  uvec2 q = uvec2(ivec2(p) + 32768);
  uint x = q.x * 0x8da6b343u ^ q.y * 0xd8163841u;
  x ^= x >> 15; x *= 0x2c1b3c6du; x ^= x >> 12;
  return float(x & 0xffffu) / 65535.0;
}
// Branch-free on purpose: llvmpipe runs divergent branches as masked SIMD with
// a cost per branch that outweighs the work they skip; selects are cheaper.
void main() {
#if FLAT && WET
  // Wet asphalt: water darkens it and makes it a dim mirror; standing water
  // (deposits) pools in patches that mirror the sky.
  float road = float(v_mat == ROAD || v_mat == MARKING) * u_wet;
  vec2 q = v_world.xy * 0.35;
  vec2 i = floor(q), f = fract(q);
  f = f * f * (3.0 - 2.0 * f);
  float nz = mix(mix(cellHash(i), cellHash(i + vec2(1, 0)), f.x), mix(cellHash(i + vec2(0, 1)), cellHash(i + vec2(1, 1)), f.x), f.y);
  float puddle = float(road > 0.0) * smoothstep(0.62 - 0.25 * u_puddles, 0.7 - 0.25 * u_puddles, nz) * step(0.05, u_puddles);
  vec3 albedo = v_albedo * (1.0 - 0.55 * road) * (1.0 - 0.5 * puddle);
  float spec = max(0.6 * road, puddle);
  float shin = mix(16.0, mix(8.0, 160.0, u_wet), step(0.001, road));
#elif FLAT
  vec3 albedo = v_albedo;
#else
  // Windows on facades: dark glass that reflects.
  vec2 c = fract(v_uv / vec2(2.6, 3.2));
  float win = float(v_mat == FACADE) * step(0.22, c.x) * step(c.x, 0.78) * step(0.3, c.y) * step(c.y, 0.8) *
              step(1.0, v_uv.y);
  float glass = max(win, float(v_mat == GLASS));
  vec3 albedo = mix(v_albedo, vec3(0.12, 0.15, 0.2), win);
  float spec = 0.5 * glass;
  float shin = mix(16.0, 80.0, glass);
#endif
  vec3 col = albedo * v_light;
#if !FLAT || WET
  vec3 n = normalize(v_normal);
  vec3 v = normalize(u_cam_pos - v_world);
  vec3 h = normalize(v + u_sun_dir);
  // x^shin without pow: (1 - shin (1 - x) / 4)^4 falls off alike near the peak.
  float x = max(1.0 - shin * (1.0 - max(dot(n, h), 0.0)) * 0.25, 0.0);
  x *= x;
  col += spec * u_sun_colour * (x * x);
  vec3 r = reflect(-v, n);
  float cf = 1.0 - max(dot(n, v), 0.0);
  float fres = 0.04 + 0.96 * cf * cf * cf * cf * cf;
  vec3 sky = mix(u_sky_horizon, u_sky_zenith, clamp(r.z, 0.0, 1.0));
  col = mix(col, sky * 0.5, clamp(spec * fres, 0.0, 0.3));
#endif
#if FLAT && WET
  col = mix(col, sky * 0.85, puddle * (0.35 + 0.5 * fres));
#endif
#if !FLAT
  col = mix(col, v_albedo * 1.4, v_emissive * float(v_mat == LAMP));
#endif
  o_colour = vec4(clamp(mix(col, u_fog_colour, v_fog), 0.0, 1.0), 1.0);
  o_id = (v_sem << 24) | (v_inst & 0xffffffu);
}
)";

// A full-screen triangle at the far plane: the sky, with clouds and the sun.
constexpr const char* kSkyVS = R"(#version 450 core
out vec2 v_ndc;
void main() {
  vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2) * 2.0 - 1.0;
  v_ndc = p;
  gl_Position = vec4(p, 1.0, 1.0);
}
)";

constexpr const char* kSkyFS = R"(#version 450 core
in vec2 v_ndc;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out uint o_id;  // semantic class << 24 | instance id
uniform mat4 u_inv_viewproj;
uniform vec3 u_cam_pos;
uniform vec3 u_sun_dir;
uniform vec3 u_sun_colour;
uniform vec3 u_sky_zenith;
uniform vec3 u_sky_horizon;
uniform vec3 u_fog_colour;
uniform float u_cloudiness;
uniform float u_fog_sky;
float hash(vec2 p) {
  uvec2 q = uvec2(ivec2(p) + 32768);
  uint x = q.x * 0x8da6b343u ^ q.y * 0xd8163841u;
  x ^= x >> 15; x *= 0x2c1b3c6du; x ^= x >> 12;
  return float(x & 0xffffu) / 65535.0;
}
float noise(vec2 p) {
  vec2 i = floor(p), f = fract(p);
  f = f * f * (3.0 - 2.0 * f);
  return mix(mix(hash(i), hash(i + vec2(1, 0)), f.x), mix(hash(i + vec2(0, 1)), hash(i + vec2(1, 1)), f.x), f.y);
}
void main() {
  vec4 far = u_inv_viewproj * vec4(v_ndc, 1.0, 1.0);
  vec3 d = normalize(far.xyz / far.w - u_cam_pos);
  float up = clamp(d.z, 0.0, 1.0);
  vec3 col = mix(u_sky_horizon, u_sky_zenith, pow(up, 0.6));
  float sun = max(dot(d, u_sun_dir), 0.0);
  col += u_sun_colour * (pow(sun, 800.0) * 4.0 + pow(sun, 12.0) * 0.25) * (1.0 - u_cloudiness);
  if (d.z > 0.0 && u_cloudiness > 0.08) {
    vec2 p = d.xy / (d.z + 0.08) * 2.0;
    float c = noise(p) * 0.55 + noise(p * 2.3) * 0.3 + noise(p * 5.1) * 0.15;
    float cover = smoothstep(1.0 - u_cloudiness * 1.1, 1.0, c + u_cloudiness * 0.35);
    vec3 cloud = mix(vec3(0.95), u_fog_colour * 0.85, u_cloudiness);
    col = mix(col, cloud, cover * smoothstep(0.0, 0.15, d.z));
  }
  col = mix(col, u_fog_colour, u_fog_sky * (1.0 - up));
  o_colour = vec4(clamp(col, 0.0, 1.0), 1.0);
  o_id = 13u << 24;
}
)";

// Rain over the colour target only: streaks and lens droplets, placed by a
// hash of the frame number so a frame always renders the same.
constexpr const char* kRainVS = R"(#version 450 core
uniform uint u_seed;
uniform int u_streaks;
uniform float u_aspect;
uniform float u_wind;
out vec2 v_local;
flat out int v_kind;
float h(uint x) {
  x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
  return float(x) / 4294967295.0;
}
void main() {
  int id = gl_VertexID / 6, k = gl_VertexID % 6;
  vec2 corner = vec2[6](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1), vec2(-1, 1))[k];
  uint s = u_seed * 9781u + uint(id) * 6271u;
  vec2 c = vec2(h(s), h(s + 1u)) * 2.0 - 1.0;
  v_local = corner;
  if (id < u_streaks) {
    v_kind = 0;
    float len = 0.04 + 0.1 * h(s + 2u), wid = 0.0015 + 0.002 * h(s + 3u);
    vec2 dir = normalize(vec2(u_wind, 1.0));  // NDC y points down the image (see projection())
    vec2 side = vec2(-dir.y, dir.x);
    vec2 p = c + dir * corner.y * len + side * corner.x * wid;
    gl_Position = vec4(p.x, p.y, 0.0, 1.0);
  } else {
    v_kind = 1;
    float r = 0.02 + 0.05 * h(s + 4u);
    gl_Position = vec4(c + corner * vec2(r / u_aspect, r), 0.0, 1.0);
  }
}
)";

constexpr const char* kRainFS = R"(#version 450 core
in vec2 v_local;
flat in int v_kind;
layout(location = 0) out vec4 o_colour;
uniform float u_brightness;
void main() {
  if (v_kind == 0) {
    float a = (1.0 - abs(v_local.x)) * (1.0 - abs(v_local.y) * 0.6) * 0.35;
    o_colour = vec4(vec3(0.85) * u_brightness, a);
  } else {
    float r = length(v_local);
    if (r > 1.0) discard;
    float rim = smoothstep(0.6, 1.0, r);
    o_colour = vec4(mix(vec3(0.9), vec3(0.35), rim) * u_brightness, 0.35 * (1.0 - r * r) + 0.25 * rim);
  }
}
)";

// The bare baseline: positions only.
constexpr const char* kBareVS = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
layout(location = 5) in vec4 i_m0;
layout(location = 6) in vec4 i_m1;
layout(location = 7) in vec4 i_m2;
layout(location = 8) in vec4 i_m3;
uniform mat4 u_viewproj;
void main() { gl_Position = u_viewproj * (mat4(i_m0, i_m1, i_m2, i_m3) * vec4(a_pos, 1.0)); }
)";
constexpr const char* kBareFS = R"(#version 450 core
layout(location = 0) out vec4 o_colour;
layout(location = 1) out uint o_id;  // semantic class << 24 | instance id
void main() { o_colour = vec4(0.5); o_id = 7u << 24; }
)";

// Shadow decals (shadows.h), blended as dst * k + src with k the blend
// colour: src is the fog's share (1 - k) f F, with u_fog_colour = (1 - k) F.
constexpr const char* kDecalVS = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_viewproj;
uniform vec3 u_cam_pos;
uniform float u_fog_density;
out float v_fog;
void main() {
  v_fog = 1.0 - exp(-u_fog_density * length(u_cam_pos - a_pos));
  gl_Position = u_viewproj * vec4(a_pos, 1.0);
}
)";
constexpr const char* kDecalFS = R"(#version 450 core
in float v_fog;
layout(location = 0) out vec4 o_colour;
uniform vec3 u_fog_colour;
void main() { o_colour = vec4(u_fog_colour * v_fog, 0.0); }
)";

}  // namespace dt::shaders
