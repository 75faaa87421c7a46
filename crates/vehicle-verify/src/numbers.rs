//! Numbers as people read them, in every message and rendering: [`sig`] and [`tidy_numbers`].
//! The computation's error messages use them too, so they belong to no renderer.

/// A number for a person to read: 6 significant digits, trailing zeros dropped, in scientific
/// notation beyond 1e9 or below 1e-4 (`1e308`, not 309 digits), never `-0`; `NaN` and `inf`
/// as such.
pub fn sig(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-4..1e9).contains(&a) {
        let s = format!("{x:.5e}");
        let (m, e) = s.split_once('e').expect("an exponent");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return format!("{m}e{e}");
    }
    let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// `text` with every number written in more than 21 characters (`1e308` as 309 digits,
/// `1e-300` as 302) in [`sig`]'s 6 significant digits, and every minus zero without its sign:
/// the last line of defence of "no 300-digit numbers, no -0" for text from every layer (the
/// terminal, report.md, error messages). A run of 21 characters or fewer (an index, a hash's
/// digits, a shortest round-trip form) is left as it is.
pub fn tidy_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut copied = 0;
    let mut i = 0;
    while i < b.len() {
        let word_before =
            i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        if !b[i].is_ascii_digit() || word_before {
            i += 1;
            continue;
        }
        // A sign right before the digits, unless it joins two words (`a-0`).
        let neg = i > 0 && b[i - 1] == b'-' && (i < 2 || !b[i - 2].is_ascii_alphanumeric());
        let start = if neg { i - 1 } else { i };
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        // A trailing full stop ends a sentence, not the number.
        while j > i + 1 && b[j - 1] == b'.' {
            j -= 1;
        }
        let mantissa_end = j;
        // An exponent: `e-5`, `e0`.
        if j + 1 < b.len() && b[j] == b'e' {
            let k = j + 1 + usize::from(b[j + 1] == b'-' || b[j + 1] == b'+');
            if k < b.len() && b[k].is_ascii_digit() {
                j = k;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
            }
        }
        let (token, mantissa) = (&text[start..j], &text[i..mantissa_end]);
        let in_word = j < b.len() && (b[j].is_ascii_alphabetic() || b[j] == b'_');
        if let (Ok(x), false) = (token.parse::<f64>(), in_word) {
            let replacement = if mantissa.len() > 21 {
                Some(sig(x))
            } else if x == 0.0 && neg {
                Some(token[1..].to_string())
            } else {
                None
            };
            if let Some(r) = replacement {
                out.push_str(&text[copied..start]);
                out.push_str(&r);
                copied = j;
            }
        }
        i = j.max(i + 1);
    }
    out.push_str(&text[copied..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tidy_numbers_shortens_long_ones_and_drops_minus_zero() {
        let big = format!("V = {} m/s: no", 1e308);
        assert_eq!(tidy_numbers(&big), "V = 1e308 m/s: no");
        assert_eq!(
            tidy_numbers(&format!("theta = {} rad", -1e300)),
            "theta = -1e300 rad"
        );
        assert_eq!(tidy_numbers(&format!("x = {}.", 1e-300)), "x = 1e-300.");
        let keep = "run 12 of 200, t = 0.010000000000000231, 3.3479737463719113e-299, a1234567890123456789012.csv, sha 40412a0da210d09";
        assert_eq!(tidy_numbers(keep), keep);
        assert_eq!(tidy_numbers("--runs 2..9: 0..4"), "--runs 2..9: 0..4");
        assert_eq!(
            tidy_numbers("m = -0: must be > 0, x = -0.0, [-0.000000e0 1]"),
            "m = 0: must be > 0, x = 0.0, [0.000000e0 1]"
        );
        assert_eq!(
            tidy_numbers("t = -0.5, id a-0, -0x"),
            "t = -0.5, id a-0, -0x"
        );
    }

    #[test]
    fn significant_digits_scientific_beyond_no_minus_zero() {
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(-0.0), "0");
        assert_eq!(sig(-1e-20), "-1e-20");
        assert_eq!(sig(1e308), "1e308");
        assert_eq!(sig(f64::MAX), "1.79769e308");
        assert_eq!(sig(1e200), "1e200");
        assert_eq!(sig(2.0), "2");
        assert_eq!(sig(std::f64::consts::FRAC_PI_2), "1.5708");
        assert_eq!(sig(13.8889), "13.8889");
        assert_eq!(sig(50.00004), "50");
        assert_eq!(sig(-0.000001), "-1e-6");
        assert_eq!(sig(123456789.0), "123456789");
        assert_eq!(sig(-0.00004), "-4e-5");
        assert_eq!(sig(-0.0000000001 * 0.0), "0");
        assert_eq!(sig(f64::NAN), "NaN");
    }
}
