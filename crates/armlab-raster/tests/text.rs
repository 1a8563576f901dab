//! Text layout against the font's own metrics (read with ab_glyph directly) and placement.

mod common;

use ab_glyph::{Font, FontArc};
use armlab_raster::{Error, VAlign};
use common::{canvas, font_bytes, ink_box, BLACK};

fn font() -> FontArc {
    FontArc::try_from_vec(font_bytes()).unwrap()
}

#[test]
fn the_extent_is_the_advances_plus_kerning() {
    let f = font();
    let c = canvas(10, 10);
    let upem = f.units_per_em().unwrap() as f64;
    for (s, size) in [("ab", 20.0), ("AV", 13.0), ("To", 31.5)] {
        let ids: Vec<_> = s.chars().map(|ch| f.glyph_id(ch)).collect();
        let units = f.h_advance_unscaled(ids[0]) as f64
            + f.kern_unscaled(ids[0], ids[1]) as f64
            + f.h_advance_unscaled(ids[1]) as f64;
        let (w, asc, desc) = c.text_extent(s, size).unwrap();
        assert!(
            (w - units * size / upem).abs() < 1e-4,
            "{s}: {w} vs {}",
            units * size / upem
        );
        assert!((asc - f.ascent_unscaled() as f64 * size / upem).abs() < 1e-9);
        assert!((desc + f.descent_unscaled() as f64 * size / upem).abs() < 1e-9);
        assert!(asc > 0.0 && desc > 0.0);
    }
    // kerning is applied where the font has it
    let (av, _, _) = c.text_extent("AV", 100.0).unwrap();
    let (a, _, _) = c.text_extent("A", 100.0).unwrap();
    let (v, _, _) = c.text_extent("V", 100.0).unwrap();
    let kern = f.kern_unscaled(f.glyph_id('A'), f.glyph_id('V')) as f64 * 100.0 / upem;
    assert!((av - (a + v + kern)).abs() < 1e-4);
    assert_eq!(c.text_extent("", 10.0).unwrap().0, 0.0);
}

#[test]
fn right_aligned_text_ends_at_the_anchor() {
    let f = font();
    let upem = f.units_per_em().unwrap() as f64;
    let size = 40.0;
    let id = f.glyph_id('H');
    let bounds = f.outline(id).unwrap().bounds;
    let rsb = (f.h_advance_unscaled(id) - bounds.max.x) as f64 * size / upem;
    let top = bounds.min.y.max(bounds.max.y) as f64 * size / upem;
    let mut c = canvas(200, 100);
    let (x, y) = (150.0, 70.0);
    c.text("HH", x, y, size, BLACK, 1.0, VAlign::Baseline, 0.0, None)
        .unwrap();
    let (_, j0, i1, j1) = ink_box(&c, 0.02).unwrap();
    // the ink's right edge is the anchor minus the last glyph's right side bearing
    assert!(
        ((i1 + 1) as f64 - (x - rsb)).abs() <= 1.0,
        "right ink edge {} vs {}",
        i1 + 1,
        x - rsb
    );
    // H sits on the baseline and rises to its outline's top
    assert!(((j1 + 1) as f64 - y).abs() <= 1.0, "bottom {}", j1 + 1);
    assert!(
        (j0 as f64 - (y - top)).abs() <= 1.0,
        "top {j0} vs {}",
        y - top
    );
    // centred: half the advance each side
    let (w, _, _) = c.text_extent("HH", size).unwrap();
    let mut c2 = canvas(200, 100);
    c2.text(
        "HH",
        100.0,
        y,
        size,
        BLACK,
        0.5,
        VAlign::Baseline,
        0.0,
        None,
    )
    .unwrap();
    let (i0b, _, i1b, _) = ink_box(&c2, 0.02).unwrap();
    let lsb = bounds.min.x as f64 * size / upem;
    assert!((i0b as f64 - (100.0 - w / 2.0 + lsb)).abs() <= 1.0);
    assert!(((i1b + 1) as f64 - (100.0 + w / 2.0 - rsb)).abs() <= 1.0);
}

#[test]
fn vertical_alignment_puts_the_named_line_at_y() {
    let c0 = canvas(10, 10);
    let size = 30.0;
    let (_, asc, desc) = c0.text_extent("H", size).unwrap();
    let f = font();
    let b = f.outline(f.glyph_id('H')).unwrap().bounds;
    // (ab_glyph's outline bounds hold y_max in min.y)
    let top = b.min.y.max(b.max.y) as f64 * size / f.units_per_em().unwrap() as f64;
    let y = 50.0;
    for (va, baseline) in [
        (VAlign::Baseline, y),
        (VAlign::Top, y + asc),
        (VAlign::Bottom, y - desc),
        (VAlign::Center, y + 0.5 * (asc - desc)),
    ] {
        let mut c = canvas(60, 100);
        c.text("H", 10.0, y, size, BLACK, 0.0, va, 0.0, None)
            .unwrap();
        let (_, j0, _, j1) = ink_box(&c, 0.02).unwrap();
        assert!(
            ((j1 + 1) as f64 - baseline).abs() <= 1.0,
            "{va:?}: bottom {} vs {baseline}",
            j1 + 1
        );
        assert!(
            (j0 as f64 - (baseline - top)).abs() <= 1.0,
            "{va:?}: top {j0}"
        );
    }
}

#[test]
fn text_turned_90_degrees_reads_upwards() {
    let size = 24.0;
    let mut flat = canvas(200, 200);
    flat.text(
        "Height",
        40.0,
        100.0,
        size,
        BLACK,
        0.0,
        VAlign::Baseline,
        0.0,
        None,
    )
    .unwrap();
    let (a0, b0, a1, b1) = ink_box(&flat, 0.02).unwrap();
    let mut up = canvas(200, 200);
    let (x, y) = (100.0, 150.0);
    up.text(
        "Height",
        x,
        y,
        size,
        BLACK,
        0.0,
        VAlign::Baseline,
        90.0,
        None,
    )
    .unwrap();
    let (c0, d0, c1, d1) = ink_box(&up, 0.02).unwrap();
    let (w, h) = ((a1 - a0) as i64, (b1 - b0) as i64);
    let (w2, h2) = ((c1 - c0) as i64, (d1 - d0) as i64);
    assert!(
        (w2 - h).abs() <= 1 && (h2 - w).abs() <= 1,
        "flat {w}x{h}, turned {w2}x{h2}"
    );
    // reading upwards from the anchor: the ink is above y, the baseline at x (descender "g"
    // right of it, the letters' bodies left of it)
    assert!((d1 as f64) < y + 1.0 && (d0 as f64) > y - 120.0);
    assert!((c0 as f64) < x && (c1 as f64) > x && (c0 as f64) > x - 25.0);
    // the first letter ("H") is at the bottom: the bottom rows of ink are left of the baseline
    let d = common::darkness(&up);
    let bottom_row = (d1 - 2) as usize;
    let inked: Vec<usize> = (0..200).filter(|i| d[bottom_row * 200 + i] > 0.5).collect();
    assert!(inked.iter().all(|i| (*i as f64) < x), "{inked:?}");
}

#[test]
fn line_breaks_and_bad_numbers_are_refused() {
    let mut c = canvas(50, 50);
    let e = c
        .text(
            "a\nb",
            1.0,
            1.0,
            10.0,
            BLACK,
            0.0,
            VAlign::Baseline,
            0.0,
            None,
        )
        .unwrap_err();
    assert!(
        matches!(&e, Error::Argument { name, .. } if name == "s"),
        "{e}"
    );
    assert!(e.to_string().contains("\\n"), "{e}");
    for (size, x, ha, rot, want) in [
        (0.0, 1.0, 0.0, 0.0, "size"),
        (-3.0, 1.0, 0.0, 0.0, "size"),
        (10.0, f64::NAN, 0.0, 0.0, "x"),
        (10.0, 1.0, f64::INFINITY, 0.0, "ha"),
        (10.0, 1.0, 0.0, f64::NAN, "rotation"),
    ] {
        let e = c
            .text("a", x, 1.0, size, BLACK, ha, VAlign::Top, rot, None)
            .unwrap_err();
        assert!(
            matches!(&e, Error::Argument { name, .. } if name == want),
            "{e}"
        );
    }
    assert!(c.text_extent("a", f64::NAN).is_err());
    let e = VAlign::parse("va", "middle").unwrap_err();
    assert!(
        e.to_string()
            .contains("\"baseline\", \"top\", \"bottom\" or \"center\""),
        "{e}"
    );
    // a character the font lacks draws its .notdef glyph (a box), not nothing
    c.text(
        "\u{10FFFD}",
        10.0,
        40.0,
        30.0,
        BLACK,
        0.0,
        VAlign::Baseline,
        0.0,
        None,
    )
    .unwrap();
    assert!(ink_box(&c, 0.5).is_some());
}
