//! The meridian rotation of `Sky.stokes` against the renderer's reference,
//! `skypol_render::map::meridian_stokes`, for arbitrary directions and bases (the light fields of
//! the project report in the meridian basis already, so the Python tests only reach the
//! rotation near the identity).

use glam::{DVec3, DVec4};
use skypol_render::map::meridian_stokes;

use super::{meridian_rotation, rotate, rotate_to_meridian};

/// A deterministic spread of numbers in [-1, 1) (splitmix64).
fn spread(i: u64) -> f64 {
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Upper-hemisphere unit views (the zenith among them) with unit bases perpendicular to them at
/// arbitrary angles, and arbitrary Stokes vectors.
fn cases(n: usize) -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec4>) {
    let mut views = Vec::new();
    let mut bases = Vec::new();
    let mut stokes = Vec::new();
    for i in 0..n as u64 {
        let v = if i == 3 {
            DVec3::Z
        } else {
            DVec3::new(spread(6 * i), spread(6 * i + 1), spread(6 * i + 2).abs() + 1e-3).normalize()
        };
        let a = DVec3::new(spread(6 * i + 3), spread(6 * i + 4), spread(6 * i + 5));
        let b = (a - v * a.dot(v)).normalize();
        views.push(v);
        bases.push(b);
        stokes.push(DVec4::new(1.0, spread(7 * i), spread(7 * i + 1), spread(7 * i + 2)) * 3.0);
    }
    (views, bases, stokes)
}

#[test]
fn rotation_is_meridian_stokes_for_arbitrary_bases() {
    let (views, bases, stokes) = cases(1003);
    let mut got = stokes.clone();
    rotate_to_meridian(&mut got, &views, &bases);
    let mut largest_turn = 0.0f64;
    for j in 0..views.len() {
        let want = meridian_stokes(views[j], bases[j], &stokes[j..j + 1], &[1.0]);
        let err = (got[j] - want).abs().max_element();
        assert!(err <= 1e-13 * stokes[j].x, "direction {j}: {:?} vs {want:?} ({err:e})", got[j]);
        // The scalar form gives the same as the lanes.
        let one = rotate(stokes[j], meridian_rotation(views[j], bases[j]));
        assert_eq!(one, got[j], "direction {j}");
        largest_turn = largest_turn.max((got[j].y - stokes[j].y).abs());
    }
    assert!(largest_turn > 1.0, "the bases are arbitrary: the rotation is not near the identity");
}

#[test]
fn degenerate_basis_is_not_rotated() {
    // A basis along the view (not perpendicular): c = s = 0, as meridian_stokes leaves it.
    let v = DVec3::new(0.0, 0.6, 0.8);
    assert_eq!(meridian_rotation(v, v * 2.0), (1.0, 0.0));
    let s = DVec4::new(1.0, 0.2, 0.3, 0.0);
    assert_eq!(meridian_stokes(v, v * 2.0, &[s], &[1.0]), s);
}
