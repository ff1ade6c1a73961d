//! Numbers in messages as a person writes them.

/// At most 6 significant digits (0.4, not 0.39999999999999997), in scientific form when
/// very large or small; a 100-digit input prints in a dozen characters.
pub fn readable(v: f64) -> String {
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{rounded:e}")
    } else {
        format!("{rounded}")
    }
}

#[cfg(test)]
mod tests {
    use super::readable;

    #[test]
    fn rounds_to_what_was_written_and_keeps_extremes_short() {
        assert_eq!(readable(0.39999999999999997), "0.4");
        assert_eq!(readable(-0.194), "-0.194");
        assert_eq!(readable(1e308), "1e308");
        assert_eq!(readable(5e-324), "5e-324");
        assert_eq!(readable(123456789.0), "1.23457e8");
        assert_eq!(readable(f64::NAN), "NaN");
        assert_eq!(readable(f64::NEG_INFINITY), "-inf");
    }
}
