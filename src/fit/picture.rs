//! A picture of what the fit saw (`marionette rig --debug-picture PATH.png`): the mesh seen from
//! the front, the medial spheres as circles, the sphere graph (centres and edges) and the fitted skeleton,
//! drawn on the CPU into an image (docs/rigging.md, "Medial spheres and graph"). Orthographic,
//! looking along −Z at a mesh that faces +Z; the spheres, edges and bones show through the body.

use glam::{DVec2, DVec3};
use image::{Rgba, RgbaImage};

use crate::fit::embed::Fit;

const BACKGROUND: [u8; 3] = [250, 250, 250];
/// The mesh's shade runs from this grey (grazing) to white (facing the viewer).
const MESH_DARK: f64 = 120.0;
const MESH_LIGHT: f64 = 225.0;
const SPHERE: [u8; 3] = [68, 119, 170];
const EDGE: [u8; 3] = [238, 119, 51];
const BONE: [u8; 3] = [170, 20, 60];
const JOINT: [u8; 3] = [20, 20, 20];

/// The share of the picture the mesh's larger extent (width or height) fills.
const FILL: f64 = 0.92;

/// Draws the front view, `size` pixels square.
pub fn front_view(positions: &[DVec3], triangles: &[[u32; 3]], fit: &Fit, size: u32) -> RgbaImage {
    let size = size.max(16);
    let mut image = RgbaImage::from_pixel(size, size, rgba(BACKGROUND));
    let (lo, hi) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let extent = (hi - lo).truncate().max_element();
    if !(extent > 0.0 && extent.is_finite()) {
        return image;
    }
    let view = View {
        centre: ((lo + hi) * 0.5).truncate(),
        pixels_per_unit: FILL * size as f64 / extent,
        size: size as f64,
    };
    draw_mesh(&mut image, &view, positions, triangles);
    for sphere in &fit.medial.spheres {
        let radius = sphere.radius * view.pixels_per_unit;
        circle(&mut image, view.project(sphere.centre), radius, SPHERE);
    }
    for &(a, b) in &fit.medial.edges {
        let (a, b) = (fit.medial.spheres[a].centre, fit.medial.spheres[b].centre);
        line(&mut image, view.project(a), view.project(b), 0.5, EDGE);
    }
    for sphere in &fit.medial.spheres {
        disc(&mut image, view.project(sphere.centre), 1.5, EDGE);
    }
    for joint in &fit.joints {
        if let Some(parent) = joint.parent {
            let (a, b) = (fit.joints[parent].position, joint.position);
            line(&mut image, view.project(a), view.project(b), 1.5, BONE);
        }
    }
    for joint in &fit.joints {
        disc(&mut image, view.project(joint.position), 2.5, JOINT);
    }
    image
}

/// Mesh coordinates to pixels: x to the right, y up.
struct View {
    centre: DVec2,
    pixels_per_unit: f64,
    size: f64,
}

impl View {
    fn project(&self, p: DVec3) -> DVec2 {
        let q = (p.truncate() - self.centre) * self.pixels_per_unit;
        DVec2::new(0.5 * self.size + q.x, 0.5 * self.size - q.y)
    }
}

/// The triangles with a depth buffer (nearer is larger z), shaded by how squarely each faces
/// the viewer.
fn draw_mesh(image: &mut RgbaImage, view: &View, positions: &[DVec3], triangles: &[[u32; 3]]) {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions.get(i as usize).copied());
        let (Some(a), Some(b), Some(c)) = (a, b, c) else {
            continue;
        };
        let normal = (b - a).cross(c - a).normalize_or_zero();
        let shade = MESH_DARK + (MESH_LIGHT - MESH_DARK) * normal.z.abs();
        let colour = [shade.round() as u8; 3];
        let (pa, pb, pc) = (view.project(a), view.project(b), view.project(c));
        let area = edge_function(pa, pb, pc);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = pa.x.min(pb.x).min(pc.x).floor().max(0.0) as usize;
        let x1 = (pa.x.max(pb.x).max(pc.x).ceil().max(0.0) as usize).min(w - 1);
        let y0 = pa.y.min(pb.y).min(pc.y).floor().max(0.0) as usize;
        let y1 = (pa.y.max(pb.y).max(pc.y).ceil().max(0.0) as usize).min(h - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let (wa, wb, wc) = (
                    edge_function(pb, pc, p) / area,
                    edge_function(pc, pa, p) / area,
                    edge_function(pa, pb, p) / area,
                );
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let z = wa * a.z + wb * b.z + wc * c.z;
                if z > depth[y * w + x] {
                    depth[y * w + x] = z;
                    image.put_pixel(x as u32, y as u32, rgba(colour));
                }
            }
        }
    }
}

/// Twice the signed area of the triangle (a, b, p).
fn edge_function(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

fn rgba([r, g, b]: [u8; 3]) -> Rgba<u8> {
    Rgba([r, g, b, 255])
}

fn plot(image: &mut RgbaImage, x: i64, y: i64, colour: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < image.width() && (y as u32) < image.height() {
        image.put_pixel(x as u32, y as u32, rgba(colour));
    }
}

/// A filled disc of `radius` pixels.
fn disc(image: &mut RgbaImage, centre: DVec2, radius: f64, colour: [u8; 3]) {
    let r = radius.ceil() as i64;
    let (cx, cy) = (centre.x.floor() as i64, centre.y.floor() as i64);
    for dy in -r..=r {
        for dx in -r..=r {
            if ((dx * dx + dy * dy) as f64) <= radius * radius {
                plot(image, cx + dx, cy + dy, colour);
            }
        }
    }
}

/// A segment `half_width` pixels either side of its axis (a one-pixel line below 0.5).
fn line(image: &mut RgbaImage, a: DVec2, b: DVec2, half_width: f64, colour: [u8; 3]) {
    let steps = (a.distance(b).ceil() as usize).max(1);
    for i in 0..=steps {
        let p = a.lerp(b, i as f64 / steps as f64);
        if half_width <= 0.5 {
            plot(image, p.x.floor() as i64, p.y.floor() as i64, colour);
        } else {
            disc(image, p, half_width, colour);
        }
    }
}

/// A one-pixel circle outline.
fn circle(image: &mut RgbaImage, centre: DVec2, radius: f64, colour: [u8; 3]) {
    let steps = ((std::f64::consts::TAU * radius).ceil() as usize).max(8);
    for i in 0..steps {
        let angle = std::f64::consts::TAU * i as f64 / steps as f64;
        let p = centre + DVec2::new(angle.cos(), angle.sin()) * radius;
        plot(image, p.x.floor() as i64, p.y.floor() as i64, colour);
    }
}
