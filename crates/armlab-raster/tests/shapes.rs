//! Rectangles, lines, dashes, polygons and clipping against coverage computed by hand.

mod common;

use armlab_raster::{Cap, Colors, Error};
use common::{canvas, darkness, px, BLACK};
use proptest::prelude::*;

/// The length of [a0, a1] inside [b0, b1].
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

#[test]
fn a_filled_rect_covers_exactly_its_pixels() {
    let mut c = canvas(24, 20);
    let r = [2.25, 3.0, 10.5, 8.75];
    c.fill_rect(r, BLACK, None).unwrap();
    let d = darkness(&c);
    for j in 0..20 {
        for i in 0..24 {
            let (x, y) = (i as f64, j as f64);
            let cover = overlap(x, x + 1.0, r[0], r[2]) * overlap(y, y + 1.0, r[1], r[3]);
            let got = d[j * 24 + i];
            if cover == 0.0 || cover == 1.0 {
                assert_eq!(got, cover, "pixel ({i}, {j})");
            } else {
                assert!(
                    (got - cover).abs() <= 1.0 / 255.0 + 1e-9,
                    "pixel ({i}, {j}): {got} vs {cover}"
                );
            }
        }
    }
    assert_eq!(px(&c, 5, 5), [0, 0, 0, 255]);
    assert_eq!(px(&c, 20, 15), [255, 255, 255, 255]);
}

#[test]
fn blending_is_source_over() {
    let mut c = canvas(8, 8);
    let under = [0.2, 0.4, 0.6, 1.0];
    let over = [0.9, 0.1, 0.3, 0.5];
    c.fill_rect([0.0, 0.0, 8.0, 8.0], under, None).unwrap();
    c.fill_rect([2.0, 2.0, 6.0, 6.0], over, None).unwrap();
    let p = px(&c, 3, 3);
    for k in 0..3 {
        let want = over[k] * over[3] + under[k] * (1.0 - over[3]);
        assert!(
            (p[k] as f64 / 255.0 - want).abs() <= 1.0 / 255.0,
            "channel {k}: {p:?}"
        );
    }
    assert_eq!(p[3], 255);
    // a translucent colour over white
    let mut c = canvas(4, 4);
    c.fill_rect([0.0, 0.0, 4.0, 4.0], [0.0, 0.5, 1.0, 0.25], None)
        .unwrap();
    let p = px(&c, 1, 1);
    for (k, v) in [0.0, 0.5, 1.0].iter().enumerate() {
        let want = v * 0.25 + 0.75;
        assert!(
            (p[k] as f64 / 255.0 - want).abs() <= 1.0 / 255.0,
            "channel {k}: {p:?}"
        );
    }
}

/// Darkness of rows `j` at columns 6..25 of a horizontal line from x = 2 to 30 at y, `width` wide.
fn line_rows(y: f64, width: f64) -> Vec<f64> {
    let mut c = canvas(32, 24);
    c.polyline(&[[2.0, y], [30.0, y]], BLACK, width, None, Cap::Butt, None)
        .unwrap();
    let d = darkness(&c);
    (0..24)
        .map(|j| {
            let row: Vec<f64> = (6..25).map(|i| d[j * 32 + i]).collect();
            let lo = row.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = row.iter().cloned().fold(0.0, f64::max);
            assert!(
                hi - lo <= 1.0 / 255.0 + 1e-9,
                "row {j} is not uniform: {row:?}"
            );
            hi
        })
        .collect()
}

#[test]
fn a_horizontal_line_covers_the_rows_of_its_width() {
    for (y, w) in [(10.5, 2.0), (10.5, 3.0), (10.0, 2.0), (10.25, 1.5)] {
        let rows = line_rows(y, w);
        for (j, got) in rows.iter().enumerate() {
            let want = overlap(j as f64, j as f64 + 1.0, y - w / 2.0, y + w / 2.0);
            assert!(
                (got - want).abs() <= 1.0 / 255.0 + 1e-9,
                "y {y} width {w} row {j}: {got} vs {want}"
            );
        }
    }
}

/// Runs of dark (> 0.5) pixels of row `j`: (start, length).
fn runs(d: &[f64], w: usize, j: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for i in 0..=w {
        let dark = i < w && d[j * w + i] > 0.5;
        match (dark, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i - s));
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[test]
fn dashes_have_their_lengths_along_the_whole_path() {
    let mut c = canvas(220, 20);
    // vertices at uneven places: the pattern runs on through them
    let xs = [0.0, 7.0, 13.0, 31.0, 32.5, 77.0, 150.0, 200.0];
    let pts: Vec<[f64; 2]> = xs.iter().map(|x| [*x, 10.5]).collect();
    c.polyline(&pts, BLACK, 3.0, Some([10.0, 5.0]), Cap::Butt, None)
        .unwrap();
    let d = darkness(&c);
    let r = runs(&d, 220, 10);
    let mut want: Vec<(usize, usize)> = (0..14).map(|k| (15 * k, 10)).collect();
    want[13].1 = 5; // the line ends at x = 200
    assert_eq!(r, want);
    // pixels fully inside an "on" interval are black, inside an "off" one white
    for i in 0..200 {
        let phase = i % 15;
        let v = d[10 * 220 + i];
        if phase < 10 {
            assert_eq!(v, 1.0, "pixel {i}");
        } else {
            assert_eq!(v, 0.0, "pixel {i}");
        }
    }
}

#[test]
fn a_non_finite_row_lifts_the_pen() {
    let mut c = canvas(64, 20);
    let n = f64::NAN;
    let pts = [
        [5.0, 10.5],
        [20.0, 10.5],
        [n, 1.0],
        [40.0, 10.5],
        [60.0, 10.5],
    ];
    c.polyline(&pts, BLACK, 3.0, None, Cap::Butt, None).unwrap();
    let d = darkness(&c);
    for j in 0..20 {
        for i in 0..64 {
            let on = (9..12).contains(&j) && ((5..20).contains(&i) || (40..60).contains(&i));
            assert_eq!(
                d[j * 64 + i],
                if on { 1.0 } else { 0.0 },
                "pixel ({i}, {j})"
            );
        }
    }
    // pieces of one point are skipped, even with round caps
    let mut c = canvas(32, 32);
    let inf = f64::INFINITY;
    let pts = [[5.0, 5.0], [inf, 0.0], [10.0, 10.0], [0.0, n], [20.0, 20.0]];
    c.polyline(&pts, BLACK, 4.0, None, Cap::Round, None)
        .unwrap();
    assert!(darkness(&c).iter().all(|v| *v == 0.0));
}

#[test]
fn segments_take_their_own_colours_and_skip_non_finite_ones() {
    let mut c = canvas(40, 20);
    let segs = [
        [[2.0, 5.5], [30.0, 5.5]],
        [[2.0, 10.5], [f64::NAN, 10.5]],
        [[2.0, 15.5], [30.0, 15.5]],
    ];
    let cols = [
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 1.0],
    ];
    c.segments(&segs, Colors::Each(&cols), 1.0, Cap::Butt, None)
        .unwrap();
    assert_eq!(px(&c, 10, 5), [255, 0, 0, 255]);
    assert_eq!(px(&c, 10, 10), [255, 255, 255, 255]);
    assert_eq!(px(&c, 10, 15), [0, 0, 255, 255]);
    let err = c.segments(&segs, Colors::Each(&cols[..2]), 1.0, Cap::Butt, None);
    assert!(matches!(err, Err(Error::Shape { .. })), "{err:?}");
}

#[test]
fn the_clip_rectangle_bounds_every_call() {
    let clip = Some([5.0, 4.0, 12.0, 9.0]);
    let inside = |i: usize, j: usize| (5..12).contains(&i) && (4..9).contains(&j);
    let mut c = canvas(20, 16);
    c.fill_rect([0.0, 0.0, 20.0, 16.0], BLACK, clip).unwrap();
    let mut l = canvas(20, 16);
    l.polyline(
        &[[0.0, 0.0], [20.0, 16.0], [0.0, 16.0]],
        BLACK,
        6.0,
        None,
        Cap::Round,
        clip,
    )
    .unwrap();
    let mut p = canvas(20, 16);
    let tri = [[-5.0, -5.0], [40.0, -5.0], [-5.0, 40.0]];
    p.polygons(&tri, 3, Colors::One(BLACK), 1.0, None, clip)
        .unwrap();
    let mut t = canvas(20, 16);
    t.text(
        "MMMM",
        0.0,
        14.0,
        20.0,
        BLACK,
        0.0,
        armlab_raster::VAlign::Baseline,
        0.0,
        clip,
    )
    .unwrap();
    for (name, cv) in [
        ("fill_rect", &c),
        ("polyline", &l),
        ("polygons", &p),
        ("text", &t),
    ] {
        let d = darkness(cv);
        let mut inked = 0;
        for j in 0..16 {
            for i in 0..20 {
                if !inside(i, j) {
                    assert_eq!(
                        d[j * 20 + i],
                        0.0,
                        "{name}: pixel ({i}, {j}) outside the clip"
                    );
                } else if d[j * 20 + i] > 0.0 {
                    inked += 1;
                }
            }
        }
        assert!(inked > 0, "{name}: nothing drawn inside the clip");
    }
    // the filled canvas is black exactly inside
    let d = darkness(&c);
    assert!((0..16).all(|j| (0..20).all(|i| d[j * 20 + i] == if inside(i, j) { 1.0 } else { 0.0 })));
}

#[test]
fn polygon_edges_take_the_edge_colour() {
    let mut c = canvas(30, 30);
    let sq = [[5.0, 5.0], [25.0, 5.0], [25.0, 25.0], [5.0, 25.0]];
    let red = [1.0, 0.0, 0.0, 1.0];
    c.polygons(
        &sq,
        4,
        Colors::One(BLACK),
        2.0,
        Some(Colors::One(red)),
        None,
    )
    .unwrap();
    assert_eq!(px(&c, 15, 15), [0, 0, 0, 255]);
    // the 2 px edge centred on x = 5 covers columns 4 and 5 (beyond the corners' round joins)
    assert_eq!(px(&c, 4, 15), [255, 0, 0, 255]);
    assert_eq!(px(&c, 5, 15), [255, 0, 0, 255]);
    assert_eq!(px(&c, 3, 15), [255, 255, 255, 255]);
    // a polygon with a non-finite vertex is skipped
    let mut c = canvas(30, 30);
    let bad = [[5.0, 5.0], [25.0, f64::NAN], [25.0, 25.0], [5.0, 25.0]];
    c.polygons(&bad, 4, Colors::One(BLACK), 1.0, None, None)
        .unwrap();
    assert!(darkness(&c).iter().all(|v| *v == 0.0));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn a_triangle_covers_its_area(
        x in proptest::collection::vec(1.0f64..63.0, 3),
        y in proptest::collection::vec(1.0f64..63.0, 3),
    ) {
        let area = 0.5 * ((x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])).abs();
        let sides = [(0, 1), (1, 2), (2, 0)].map(|(a, b)| (x[b] - x[a]).hypot(y[b] - y[a]));
        let longest = sides.iter().cloned().fold(0.0, f64::max);
        // big enough and not a sliver (its height over the longest side at least 4 px)
        prop_assume!(area >= 100.0 && 2.0 * area / longest >= 4.0);
        let mut c = canvas(64, 64);
        let tri = [[x[0], y[0]], [x[1], y[1]], [x[2], y[2]]];
        c.polygons(&tri, 3, Colors::One(BLACK), 0.0, None, None).unwrap();
        let total: f64 = darkness(&c).iter().sum();
        prop_assert!((total - area).abs() <= 0.01 * area, "coverage {} vs area {}", total, area);
    }
}

#[test]
fn bad_arguments_are_errors_naming_them() {
    let mut c = canvas(10, 10);
    let name = |e: Error| match e {
        Error::Argument { name, .. } | Error::Shape { name, .. } => name,
        Error::Io { path, .. } => path,
    };
    let pts = [[0.0, 0.0], [5.0, 5.0]];
    let e = c
        .polyline(&pts, BLACK, 0.0, None, Cap::Butt, None)
        .unwrap_err();
    assert_eq!(name(e), "width");
    let e = c
        .polyline(&pts, [0.0, 0.0, 1.5, 1.0], 1.0, None, Cap::Butt, None)
        .unwrap_err();
    assert_eq!(name(e), "rgba");
    let e = c
        .polyline(&pts, [f64::NAN, 0.0, 0.0, 1.0], 1.0, None, Cap::Butt, None)
        .unwrap_err();
    assert_eq!(name(e), "rgba");
    let e = c
        .polyline(&pts, BLACK, 1.0, Some([-1.0, 2.0]), Cap::Butt, None)
        .unwrap_err();
    assert_eq!(name(e), "dash");
    let e = c
        .fill_rect([0.0, f64::INFINITY, 1.0, 1.0], BLACK, None)
        .unwrap_err();
    assert_eq!(name(e), "y0");
    let e = c
        .fill_rect([0.0, 0.0, 1.0, 1.0], BLACK, Some([3.0, 0.0, 1.0, 1.0]))
        .unwrap_err();
    assert_eq!(name(e), "clip");
    let e = Cap::parse("cap", "flat").unwrap_err();
    assert!(
        e.to_string().contains("\"butt\", \"round\" or \"square\""),
        "{e}"
    );
    assert!(matches!(
        armlab_raster::Canvas::new(0, 5, common::font_bytes()),
        Err(Error::Argument { .. })
    ));
    assert!(matches!(
        armlab_raster::Canvas::new(16385, 5, common::font_bytes()),
        Err(Error::Argument { .. })
    ));
    let e = armlab_raster::Canvas::new(5, 5, b"not a font".to_vec())
        .err()
        .unwrap();
    assert_eq!(name(e), "font");
}

#[test]
fn far_away_and_huge_coordinates_draw_what_is_visible() {
    let mut c = canvas(40, 20);
    // a line through the canvas from far outside, dashed with a short pattern: only the visible
    // length is walked, and the pattern's phase is kept
    let pts = [[-1e12, 10.5], [1e12, 10.5]];
    c.polyline(&pts, BLACK, 3.0, Some([2.0, 2.0]), Cap::Butt, None)
        .unwrap();
    let r = runs(&darkness(&c), 40, 10);
    assert!(
        r.len() >= 8 && r.iter().all(|(_, n)| (1..=2).contains(n)),
        "{r:?}"
    );
    let mut c = canvas(40, 20);
    c.polyline(
        &[[-1e300, 10.5], [1e300, 10.5]],
        BLACK,
        3.0,
        None,
        Cap::Round,
        None,
    )
    .unwrap();
    assert_eq!(px(&c, 20, 10), [0, 0, 0, 255]);
    let tri = [[-1e30, -1e30], [1e30, 0.0], [0.0, 1e30]];
    c.polygons(&tri, 3, Colors::One(BLACK), 1.0, None, None)
        .unwrap();
}

#[test]
fn png_round_trip() {
    let mut c = canvas(33, 17);
    c.fill_rect([3.3, 2.0, 20.7, 11.1], [0.1, 0.5, 0.9, 0.7], None)
        .unwrap();
    c.polyline(
        &[[0.0, 0.0], [33.0, 17.0]],
        [0.8, 0.2, 0.1, 1.0],
        2.5,
        None,
        Cap::Round,
        None,
    )
    .unwrap();
    let bytes = c.encode_png().unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (33, 17));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let rgba = c.pixels();
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    assert_eq!(&buf[..info.buffer_size()], &rgb[..]);
    let e = c
        .png(std::path::Path::new("/nonexistent-dir/x.png"))
        .unwrap_err();
    assert!(e.to_string().contains("/nonexistent-dir/x.png"), "{e}");
}

#[test]
fn a_busy_line_matches_tiny_skias_own_stroke() {
    // a jagged line of 600 points (a deterministic pseudo-random walk), round joins, width 2
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<[f64; 2]> = (0..600)
        .map(|i| {
            [
                10.0 + i as f64 * 0.3,
                40.0 + 8.0 * (i as f64 / 15.0).sin() + 4.0 * next(),
            ]
        })
        .collect();
    let mut c = canvas(200, 80);
    c.polyline(&pts, BLACK, 2.0, None, Cap::Round, None)
        .unwrap();
    let mut pm = tiny_skia::Pixmap::new(200, 80).unwrap();
    pm.fill(tiny_skia::Color::WHITE);
    let mut pb = tiny_skia::PathBuilder::new();
    pb.move_to(pts[0][0] as f32, pts[0][1] as f32);
    for p in &pts[1..] {
        pb.line_to(p[0] as f32, p[1] as f32);
    }
    let path = pb.finish().unwrap();
    let stroke = tiny_skia::Stroke {
        width: 2.0,
        line_cap: tiny_skia::LineCap::Round,
        line_join: tiny_skia::LineJoin::Round,
        ..Default::default()
    };
    let mut paint = tiny_skia::Paint::default();
    paint.set_color(tiny_skia::Color::BLACK);
    paint.anti_alias = true;
    pm.stroke_path(
        &path,
        &paint,
        &stroke,
        tiny_skia::Transform::identity(),
        None,
    );
    let ours = darkness(&c);
    let theirs: Vec<f64> = pm
        .data()
        .chunks_exact(4)
        .map(|p| (255.0 - p[0] as f64) / 255.0)
        .collect();
    let (a, b): (f64, f64) = (ours.iter().sum(), theirs.iter().sum());
    assert!((a - b).abs() <= 0.01 * b, "total coverage {a} vs {b}");
    let worst = ours
        .iter()
        .zip(&theirs)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let off = ours
        .iter()
        .zip(&theirs)
        .filter(|(x, y)| (*x - *y).abs() > 0.1)
        .count();
    eprintln!(
        "worst {worst} off {off} of {}",
        ours.iter().filter(|v| **v > 0.0).count()
    );
    assert!(
        off * 100 <= ours.iter().filter(|v| **v > 0.0).count(),
        "{off} pixels differ by > 0.1"
    );
}

#[test]
fn absurd_widths_draw_without_running_away() {
    let mut c = canvas(40, 20);
    let small = [[5.0, 5.0], [9.0, 5.0], [5.0, 9.0]];
    for w in [1e6, 1e30, 1e300] {
        c.polygons(&small, 3, Colors::One(BLACK), w, None, None)
            .unwrap();
        let red = Colors::One([1.0, 0.0, 0.0, 0.5]);
        c.polygons(&small, 3, Colors::One(BLACK), w, Some(red), None)
            .unwrap();
        c.polyline(&small, BLACK, w, Some([1.0, w]), Cap::Round, None)
            .unwrap();
        c.segments(
            &[[small[0], small[1]]],
            Colors::One(BLACK),
            w,
            Cap::Square,
            None,
        )
        .unwrap();
    }
}
