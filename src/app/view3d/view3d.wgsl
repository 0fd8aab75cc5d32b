// The 3D view: a lit, false-coloured height map, overlay lines, and the blit of the offscreen image.

struct Uniforms {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the light; w unused.
    light: vec4<f32>,
    // x: z exaggeration.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) fraction: f32,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) fraction: f32,
};

@vertex
fn vs_mesh(v: MeshIn) -> MeshOut {
    var out: MeshOut;
    let s = u.params.x;
    out.clip = u.view_proj * vec4<f32>(v.position.xy, v.position.z * s, 1.0);
    // Exaggerating z by s scales the slopes by s.
    out.normal = normalize(vec3<f32>(v.normal.xy * s, v.normal.z));
    out.fraction = v.fraction;
    return out;
}

fn colour_map(t: f32) -> vec3<f32> {
    // Five stops of viridis.
    let c0 = vec3<f32>(0.267, 0.005, 0.329);
    let c1 = vec3<f32>(0.229, 0.322, 0.546);
    let c2 = vec3<f32>(0.128, 0.567, 0.551);
    let c3 = vec3<f32>(0.369, 0.789, 0.383);
    let c4 = vec3<f32>(0.993, 0.906, 0.144);
    let x = clamp(t, 0.0, 1.0) * 4.0;
    if (x < 1.0) { return mix(c0, c1, x); }
    if (x < 2.0) { return mix(c1, c2, x - 1.0); }
    if (x < 3.0) { return mix(c2, c3, x - 2.0); }
    return mix(c3, c4, x - 3.0);
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    if (in.fraction < 0.0) {
        return vec4<f32>(0.35, 0.35, 0.35, 1.0);
    }
    let n = normalize(in.normal);
    let l = normalize(u.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + vec3<f32>(0.0, 0.0, 1.0));
    let specular = pow(max(dot(n, h), 0.0), 40.0) * 0.25;
    let c = colour_map(in.fraction) * (0.3 + 0.7 * diffuse) + vec3<f32>(specular);
    return vec4<f32>(c, 1.0);
}

struct LineIn {
    @location(0) position: vec3<f32>,
    @location(1) colour: vec4<f32>,
};

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs_line(v: LineIn) -> LineOut {
    var out: LineOut;
    out.clip = u.view_proj * vec4<f32>(v.position, 1.0);
    out.colour = v.colour;
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return in.colour;
}

