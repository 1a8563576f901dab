//! The polygon scan converter: exact coverage against areas computed by hand, shapes crossing the
//! canvas's borders, outlines grown in the fill colour, clips with fractional edges.

mod common;

use armlab_raster::Colors;
use common::{canvas, darkness, BLACK};
use proptest::prelude::*;

fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

fn area(poly: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    for (i, p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        s += p[0] * q[1] - q[0] * p[1];
    }
    0.5 * s.abs()
}

/// `poly` clipped to the half-plane where `inside` holds (Sutherland-Hodgman, one border).
fn clip_half(poly: &[[f64; 2]], inside: impl Fn([f64; 2]) -> f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for (i, p) in poly.iter().enumerate() {
        let q = poly[(i + 1) % poly.len()];
        let (dp, dq) = (inside(*p), inside(q));
        if dp >= 0.0 {
            out.push(*p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            let t = dp / (dp - dq);
            out.push([p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t]);
        }
    }
    out
}

/// The area of `poly` inside [0, w] x [0, h].
fn area_inside(poly: &[[f64; 2]], w: f64, h: f64) -> f64 {
    let mut p = poly.to_vec();
    p = clip_half(&p, |q| q[0]);
    p = clip_half(&p, |q| w - q[0]);
    p = clip_half(&p, |q| q[1]);
    p = clip_half(&p, |q| h - q[1]);
    if p.len() < 3 {
        0.0
    } else {
        area(&p)
    }
}

#[test]
fn a_rectangle_polygon_has_exact_pixel_coverage_even_across_the_borders() {
    // wider than the canvas on both sides and above: the parts outside are cut off exactly
    for r in [
        [2.3, 3.6, 17.2, 11.9],
        [-5.7, -3.2, 30.4, 9.45],
        [4.5, 2.0, 4.75, 15.0],
    ] {
        let mut c = canvas(20, 16);
        let poly = [[r[0], r[1]], [r[2], r[1]], [r[2], r[3]], [r[0], r[3]]];
        c.polygons(&poly, 4, Colors::One(BLACK), 0.0, None, None)
            .unwrap();
        let d = darkness(&c);
        for j in 0..16 {
            for i in 0..20 {
                let (x, y) = (i as f64, j as f64);
                let want = overlap(x, x + 1.0, r[0], r[2]) * overlap(y, y + 1.0, r[1], r[3]);
                let got = d[j * 20 + i];
                assert!(
                    (got - want).abs() <= 1.0 / 255.0 + 1e-9,
                    "{r:?} ({i}, {j}): {got} vs {want}"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn a_triangle_across_the_borders_covers_its_area_inside(
        x in proptest::collection::vec(-40.0f64..104.0, 3),
        y in proptest::collection::vec(-40.0f64..104.0, 3),
    ) {
        let tri = [[x[0], y[0]], [x[1], y[1]], [x[2], y[2]]];
        let want = area_inside(&tri, 64.0, 64.0);
        let mut c = canvas(64, 64);
        c.polygons(&tri, 3, Colors::One(BLACK), 0.0, None, None).unwrap();
        let got: f64 = darkness(&c).iter().sum();
        // exact area coverage: only the 8-bit rounding of each pixel remains (and slivers under
        // 1/512 of a pixel are not drawn)
        let touched = darkness(&c).iter().filter(|v| **v > 0.0).count() as f64;
        prop_assert!((got - want).abs() <= 0.5 / 255.0 * touched + 2.0 / 255.0,
            "coverage {} vs area {} ({} pixels)", got, want, touched);
    }
}

#[test]
fn an_outline_in_the_fill_colour_grows_the_polygon_with_round_corners() {
    let mut c = canvas(40, 40);
    let sq = [[10.0, 10.0], [30.0, 10.0], [30.0, 30.0], [10.0, 30.0]];
    // both orientations alike
    c.polygons(&sq, 4, Colors::One(BLACK), 4.0, None, None)
        .unwrap();
    let grown = 400.0 + 4.0 * 20.0 * 2.0 + std::f64::consts::PI * 4.0;
    let got: f64 = darkness(&c).iter().sum();
    assert!((got - grown).abs() <= 0.002 * grown, "{got} vs {grown}");
    let mut c2 = canvas(40, 40);
    let rev: Vec<[f64; 2]> = sq.iter().rev().copied().collect();
    c2.polygons(&rev, 4, Colors::One(BLACK), 4.0, None, None)
        .unwrap();
    assert_eq!(c.pixels(), c2.pixels());
    // a translucent polygon with its outline in its own colour is blended once (no darker rim)
    let mut c = canvas(40, 40);
    c.polygons(&sq, 4, Colors::One([0.0, 0.0, 0.0, 0.5]), 2.0, None, None)
        .unwrap();
    let d = darkness(&c);
    for (i, j) in [(20, 20), (10, 20), (9, 20), (20, 29)] {
        assert!(
            (d[j * 40 + i] - 0.5).abs() <= 1.0 / 255.0,
            "({i}, {j}): {}",
            d[j * 40 + i]
        );
    }
}

#[test]
fn a_concave_polygon_with_an_outline_has_no_holes() {
    let mut c = canvas(40, 40);
    let ell = [
        [5.0, 5.0],
        [15.0, 5.0],
        [15.0, 25.0],
        [35.0, 25.0],
        [35.0, 35.0],
        [5.0, 35.0],
    ];
    c.polygons(&ell, 6, Colors::One(BLACK), 1.0, None, None)
        .unwrap();
    let d = darkness(&c);
    for j in 5..35 {
        for i in 5..35 {
            let inside = i < 15 || j >= 25;
            if inside {
                assert_eq!(d[j * 40 + i], 1.0, "({i}, {j})");
            } else if i >= 16 && j < 24 {
                assert_eq!(d[j * 40 + i], 0.0, "({i}, {j})");
            }
        }
    }
    // a self-intersecting one draws without failing
    let bow = [[5.0, 5.0], [35.0, 35.0], [35.0, 5.0], [5.0, 35.0]];
    c.polygons(&bow, 4, Colors::One(BLACK), 0.5, None, None)
        .unwrap();
}

#[test]
fn a_fractional_clip_edge_covers_part_of_its_pixels() {
    let mut c = canvas(20, 16);
    let all = [[-1.0, -1.0], [21.0, -1.0], [21.0, 17.0], [-1.0, 17.0]];
    let clip = Some([5.5, 4.0, 12.25, 9.0]);
    c.polygons(&all, 4, Colors::One(BLACK), 0.0, None, clip)
        .unwrap();
    let d = darkness(&c);
    for j in 0..16 {
        for i in 0..20 {
            let (x, y) = (i as f64, j as f64);
            let want = overlap(x, x + 1.0, 5.5, 12.25) * overlap(y, y + 1.0, 4.0, 9.0);
            assert!(
                (d[j * 20 + i] - want).abs() <= 1.0 / 255.0 + 1e-9,
                "({i}, {j})"
            );
        }
    }
}
