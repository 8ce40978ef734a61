// The shaders of the offscreen renderer: rigid parts (`vs_main`, `fs_main`) and the water
// surface (`vs_water`, `fs_water`), lit by a directional light plus ambient, with
// two-sided lighting (normals turned to the eye).

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Direction the light travels (world), w unused.
    light_dir: vec4<f32>,
    // x: ambient, y: diffuse strength.
    params: vec4<f32>,
};

struct Draw {
    model: mat4x4<f32>,
    color: vec4<f32>,
    // x: paint mode (1 = buoy hull: antifouling below the rest waterline, a white band at
    // it), y: rest waterline height in the link frame, z: band half-width, w: specular.
    paint: vec4<f32>,
    // The `marker` material's colour when w > 0.5 (else a light tint of `color`).
    marker: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;
@group(1) @binding(0) var<uniform> d: Draw;

struct VIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tint: f32,
};

struct VOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) local: vec3<f32>,
    @location(3) tint: f32,
};

@vertex
fn vs_main(v: VIn) -> VOut {
    var out: VOut;
    let w = d.model * vec4<f32>(v.pos, 1.0);
    out.clip = g.view_proj * w;
    out.world = w.xyz;
    out.normal = (d.model * vec4<f32>(v.normal, 0.0)).xyz;
    out.local = v.pos;
    out.tint = v.tint;
    return out;
}

@fragment
fn fs_main(i: VOut) -> @location(0) vec4<f32> {
    var base = d.color.rgb;
    if (i.tint > 1.5) {
        base = base * 0.45;
    } else if (i.tint > 0.5) {
        if (d.marker.w > 0.5) {
            base = d.marker.rgb;
        } else {
            base = mix(base, vec3<f32>(1.0, 1.0, 1.0), 0.6);
        }
    }
    if (d.paint.x > 0.5 && i.local.z < -0.0005 && i.tint < 0.5) {
        let dz = i.local.z - d.paint.y;
        if (abs(dz) < d.paint.z) {
            base = vec3<f32>(0.95, 0.95, 0.92);
        } else if (dz < 0.0) {
            base = vec3<f32>(0.50, 0.10, 0.09);
        }
    }
    return vec4<f32>(lit(base, i.normal, i.world), d.color.a);
}

// The lit colour of `base` at a point `world` with interpolated normal `normal`.
fn lit(base: vec3<f32>, normal: vec3<f32>, world: vec3<f32>) -> vec3<f32> {
    var n = normalize(normal);
    let v = normalize(g.eye.xyz - world);
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    let l = normalize(-g.light_dir.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + v);
    // A Blinn-Phong lobe of exponent 32 by five squarings (a CPU rasteriser evaluates
    // pow() as exp2(log2), several times dearer).
    var s = max(dot(n, h), 0.0);
    s = s * s;
    s = s * s;
    s = s * s;
    s = s * s;
    s = s * s;
    let spec = s * d.paint.w;
    return base * (g.params.x + g.params.y * diffuse) + vec3<f32>(spec, spec, spec);
}

// The water surface: the same lighting with none of the parts' materials, and only the
// varyings it uses. It covers most of a frame, so a CPU rasteriser (which interpolates
// every varying and evaluates both sides of a per-pixel branch) pays for each of them.
struct WOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_water(v: VIn) -> WOut {
    var out: WOut;
    let w = d.model * vec4<f32>(v.pos, 1.0);
    out.clip = g.view_proj * w;
    out.world = w.xyz;
    out.normal = (d.model * vec4<f32>(v.normal, 0.0)).xyz;
    return out;
}

@fragment
fn fs_water(i: WOut) -> @location(0) vec4<f32> {
    return vec4<f32>(lit(d.color.rgb, i.normal, i.world), d.color.a);
}
