//! Colour scales shared by the weight views, which paint the mesh with them, and the HUD, which
//! explains them in a legend: viridis, a categorical palette, the sRGB-to-linear step of the
//! vertex colours, and [`Legend`], the description of a scale drawn on the frame. It sits below
//! both, so neither needs the other.

/// Viridis (matplotlib), sampled at 9 evenly spaced points, sRGB 8-bit.
#[rustfmt::skip]
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84], [71, 44, 122], [59, 81, 139],
    [44, 113, 142], [33, 144, 141], [39, 173, 129],
    [92, 200, 99], [170, 220, 50], [253, 231, 37],
];

/// A categorical palette of 12 well-separated sRGB colours (after Paul Tol's "muted" and
/// "bright" schemes), cycled by bone index.
#[rustfmt::skip]
const CATEGORICAL: [[u8; 3]; 12] = [
    [68, 119, 170], [238, 102, 119], [34, 136, 51], [204, 187, 68],
    [102, 204, 238], [170, 51, 119], [187, 187, 187], [51, 34, 136],
    [221, 204, 119], [17, 119, 51], [136, 34, 85], [68, 170, 153],
];

/// Viridis at `t` in 0..=1 (sRGB), linearly interpolated between the samples.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|c| (f64::from(a[c]) * (1.0 - f) + f64::from(b[c]) * f).round() as u8)
}

/// The categorical colour of bone `index` (sRGB).
pub fn categorical(index: usize) -> [u8; 3] {
    CATEGORICAL[index % CATEGORICAL.len()]
}

/// sRGB 8-bit to the linear RGBA8 the shader multiplies with (the target encodes sRGB again).
pub fn linear_rgba(srgb: [u8; 3]) -> [u8; 4] {
    let lin = |c: u8| {
        let c = f64::from(c) / 255.0;
        let l = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
        (l * 255.0).round() as u8
    };
    [lin(srgb[0]), lin(srgb[1]), lin(srgb[2]), 255]
}

/// A colour scale explained on the frame: a vertical bar with labelled ticks under a title.
#[derive(Clone, Debug)]
pub struct Legend {
    pub title: String,
    /// The colour of the scale at `t` in 0..=1 (sRGB): the same function that paints the mesh.
    pub colormap: fn(f64) -> [u8; 3],
    /// Labelled ticks: where on the scale (0 at the bottom, 1 at the top), and the text.
    pub ticks: Vec<(f64, String)>,
}
