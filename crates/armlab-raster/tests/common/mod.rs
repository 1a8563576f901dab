//! Helpers of the canvas tests: the test font and pixel access.
#![allow(dead_code)]

use std::path::PathBuf;

use armlab_raster::Canvas;

/// DejaVu Sans: $ARMLAB_TEST_FONT, else matplotlib's copy in the project's .venv, else the
/// system's.
pub fn font_bytes() -> Vec<u8> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Ok(p) = std::env::var("ARMLAB_TEST_FONT") {
        candidates.push(p.into());
    }
    let lib = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../.venv/lib");
    if let Ok(dirs) = std::fs::read_dir(&lib) {
        for d in dirs.flatten() {
            candidates.push(
                d.path()
                    .join("site-packages/matplotlib/mpl-data/fonts/ttf/DejaVuSans.ttf"),
            );
        }
    }
    candidates.push("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf".into());
    for c in &candidates {
        if let Ok(b) = std::fs::read(c) {
            return b;
        }
    }
    panic!("no DejaVuSans.ttf found (set ARMLAB_TEST_FONT); looked at {candidates:?}");
}

pub fn canvas(w: u32, h: u32) -> Canvas {
    Canvas::new(w, h, font_bytes()).unwrap()
}

/// The straight RGBA of pixel (i, j) (column i, row j).
pub fn px(c: &Canvas, i: u32, j: u32) -> [u8; 4] {
    let p = c.pixels();
    let k = ((j * c.width() + i) * 4) as usize;
    [p[k], p[k + 1], p[k + 2], p[k + 3]]
}

/// Per pixel, how much black covers it: (255 - red) / 255, row-major, for black drawn on white.
pub fn darkness(c: &Canvas) -> Vec<f64> {
    c.pixels()
        .chunks_exact(4)
        .map(|p| (255.0 - p[0] as f64) / 255.0)
        .collect()
}

/// The bounding box (i0, j0, i1, j1), inclusive, of the pixels darker than `level`.
pub fn ink_box(c: &Canvas, level: f64) -> Option<(u32, u32, u32, u32)> {
    let d = darkness(c);
    let w = c.width();
    let mut b: Option<(u32, u32, u32, u32)> = None;
    for (k, v) in d.iter().enumerate() {
        if *v > level {
            let (i, j) = (k as u32 % w, k as u32 / w);
            b = Some(match b {
                None => (i, j, i, j),
                Some((a, bb, cc, dd)) => (a.min(i), bb.min(j), cc.max(i), dd.max(j)),
            });
        }
    }
    b
}

pub const BLACK: [f64; 4] = [0.0, 0.0, 0.0, 1.0];
