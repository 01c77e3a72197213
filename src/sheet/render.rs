//! A headless picture of solved sheets, the way the paper's Fig. 8 shows them: the native sheet
//! shaded, the homogenized plate as a light blue translucent overlay. Orthographic view from
//! above at an angle, a software z-buffer, PNG bytes out.

use glam::{DMat3, DVec3};

/// A triangle mesh to draw: positions \[m\] and triangles.
pub struct Layer<'a> {
    /// Vertex positions.
    pub positions: &'a [DVec3],
    /// Triangles (vertex indices).
    pub triangles: &'a [[u32; 3]],
}

/// Pixels of one rendered layer: colour, depth, coverage.
struct Buffer {
    rgb: Vec<[f64; 3]>,
    depth: Vec<f64>,
}

/// Renders `native` shaded and `plate` over it (alpha 0.55) into a `width x height` PNG, seen
/// from azimuth -35 deg, elevation 22 deg. Empty or non-finite input gives a blank image.
pub fn overlay_png(
    native: Option<Layer>,
    plate: Option<Layer>,
    width: u32,
    height: u32,
) -> Vec<u8> {
    let (w, h) = (width.max(16) as usize, height.max(16) as usize);
    let view =
        DMat3::from_rotation_x(-68f64.to_radians()) * DMat3::from_rotation_z(-35f64.to_radians());
    let layers: Vec<&Layer> = native.iter().chain(plate.iter()).collect();
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for l in &layers {
        for p in l.positions {
            let q = view * *p;
            if q.is_finite() {
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
    }
    let mut image = vec![[1.0f64; 3]; w * h];
    if lo.is_finite() && hi.is_finite() {
        let span = (hi - lo).truncate().max_element().max(f64::MIN_POSITIVE);
        let scale = 0.9 * (w.min(h) as f64) / span;
        let centre = 0.5 * (lo + hi);
        let to_px = |p: DVec3| {
            let q = view * p;
            DVec3::new(
                0.5 * w as f64 + (q.x - centre.x) * scale,
                0.5 * h as f64 - (q.y - centre.y) * scale,
                q.z,
            )
        };
        let light = DVec3::new(0.3, 0.4, 1.0).normalize();
        if let Some(n) = &native {
            let b = rasterize(n, w, h, &to_px, view, light, [0.92, 0.90, 0.86]);
            for (px, (c, d)) in image.iter_mut().zip(b.rgb.iter().zip(&b.depth)) {
                if d.is_finite() {
                    *px = *c;
                }
            }
        }
        if let Some(p) = &plate {
            let b = rasterize(p, w, h, &to_px, view, light, [0.55, 0.78, 0.97]);
            for (px, (c, d)) in image.iter_mut().zip(b.rgb.iter().zip(&b.depth)) {
                if d.is_finite() {
                    for k in 0..3 {
                        px[k] = 0.45 * px[k] + 0.55 * c[k];
                    }
                }
            }
        }
    }
    let mut img = image::RgbImage::new(w as u32, h as u32);
    for (i, px) in image.iter().enumerate() {
        let c = px.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
        img.put_pixel((i % w) as u32, (i / w) as u32, image::Rgb(c));
    }
    let mut bytes = Vec::new();
    let _ = image::DynamicImage::ImageRgb8(img).write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageOutputFormat::Png,
    );
    bytes
}

fn rasterize(
    layer: &Layer,
    w: usize,
    h: usize,
    to_px: &dyn Fn(DVec3) -> DVec3,
    view: DMat3,
    light: DVec3,
    colour: [f64; 3],
) -> Buffer {
    let mut b = Buffer {
        rgb: vec![[1.0; 3]; w * h],
        depth: vec![f64::INFINITY; w * h],
    };
    let pts: Vec<DVec3> = layer.positions.iter().map(|&p| to_px(p)).collect();
    for t in layer.triangles {
        let [a, bb, c] = t.map(|v| pts[v as usize]);
        let [pa, pb, pc] = t.map(|v| layer.positions[v as usize]);
        let n = (view * (pb - pa).cross(pc - pa)).normalize_or_zero();
        if !(a.is_finite() && bb.is_finite() && c.is_finite()) || n == DVec3::ZERO {
            continue;
        }
        let shade = 0.35 + 0.65 * n.dot(light).abs();
        let rgb = colour.map(|v| v * shade);
        let area = (bb.x - a.x) * (c.y - a.y) - (bb.y - a.y) * (c.x - a.x);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = a.x.min(bb.x).min(c.x).floor().max(0.0) as usize;
        let x1 = (a.x.max(bb.x).max(c.x).ceil() as usize).min(w - 1);
        let y0 = a.y.min(bb.y).min(c.y).floor().max(0.0) as usize;
        let y1 = (a.y.max(bb.y).max(c.y).ceil() as usize).min(h - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((bb.x - px) * (c.y - py) - (bb.y - py) * (c.x - px)) / area;
                let w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                // Larger view z is nearer the eye (the view looks down -z).
                let z = -(w0 * a.z + w1 * bb.z + w2 * c.z);
                let k = y * w + x;
                if z < b.depth[k] {
                    b.depth[k] = z;
                    b.rgb[k] = rgb;
                }
            }
        }
    }
    b
}
