//! Numbers as REPORT.md has always printed them: Python's format-spec mini-language for the
//! few specs the report uses (`.4g`, `+.2g`, `.2e`, `.0f`, ...) and Python's `repr` of a
//! float. Hand-written because no crate implements Python's `g` rules (trailing-zero
//! stripping, the -4 <= exponent < precision switch, two-digit exponents); the digits
//! themselves come from the standard library's correctly rounded `{:.N}` / `{:.Ne}`, which
//! round as CPython does (exact binary value, ties to even). Keeping these rules keeps the
//! report's tables byte-identical to those of the Python report it replaces.

/// A value as `format(float(x), spec)` prints it; `None` (the Python report's
/// TypeError/ValueError case: an empty CSV cell, a missing key) prints `-`.
pub fn fmt(x: Option<f64>, spec: &str) -> String {
    match x {
        Some(v) => format_spec(v, spec),
        None => "-".to_string(),
    }
}

/// A CSV cell as the Python report read it: `float(cell)`, `None` if it does not parse.
pub fn parse(cell: &str) -> Option<f64> {
    let t = cell.trim();
    let lower = t.to_ascii_lowercase();
    // Python's float() takes inf/infinity/nan in any case, with a sign; Rust's parse too,
    // but spelled differently for "nan" with a sign.
    match lower.trim_start_matches(['+', '-']) {
        "nan" => Some(f64::NAN),
        _ => t.parse().ok(),
    }
}

/// `format(v, spec)` for spec = `[+].P(g|e|f)`. Panics on any other spec: the specs are
/// the report's own constants.
pub fn format_spec(v: f64, spec: &str) -> String {
    let (plus, rest) = match spec.strip_prefix('+') {
        Some(r) => (true, r),
        None => (false, spec),
    };
    let kind = rest.chars().last().expect("a format spec");
    let precision: usize = rest
        .strip_prefix('.')
        .and_then(|r| r[..r.len() - 1].parse().ok())
        .unwrap_or_else(|| panic!("unsupported format spec {spec:?}"));
    let body = if v.is_nan() {
        "nan".to_string()
    } else if v.is_infinite() {
        if v < 0.0 { "-inf" } else { "inf" }.to_string()
    } else {
        match kind {
            'f' => format!("{v:.precision$}"),
            'e' => python_exponent(&format!("{v:.precision$e}")),
            'g' => general(v, precision.max(1)),
            _ => panic!("unsupported format spec {spec:?}"),
        }
    };
    if plus && !body.starts_with('-') {
        format!("+{body}")
    } else {
        body
    }
}

/// Python's `g`: scientific if the exponent (after rounding to `p` digits) is below -4 or
/// at least `p`, fixed otherwise; trailing zeros and a bare point removed.
fn general(v: f64, p: usize) -> String {
    let sci = format!("{v:.*e}", p - 1);
    let (_, exp) = sci.split_once('e').expect("{:e} has an exponent");
    let exp: i64 = exp.parse().expect("an integer exponent");
    if exp < -4 || exp >= p as i64 {
        let (mantissa, _) = sci.split_once('e').unwrap();
        python_exponent(&format!("{}e{exp}", strip_zeros(mantissa)))
    } else {
        let decimals = (p as i64 - 1 - exp) as usize;
        strip_zeros(&format!("{v:.decimals$}")).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Rust's `1.5e-5` as Python writes it: `1.5e-05` (a sign and at least two digits).
fn python_exponent(rust: &str) -> String {
    let (mantissa, exp) = rust.split_once('e').expect("an exponent");
    let (sign, digits) = match exp.strip_prefix('-') {
        Some(d) => ('-', d),
        None => ('+', exp),
    };
    format!("{mantissa}e{sign}{digits:0>2}")
}

/// Python's `repr(float)` (`str` too): the shortest digits that round-trip, fixed between
/// 1e-4 and 1e16 with at least one decimal (`2.0`), scientific outside (`1e-05`).
pub fn repr(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v < 0.0 { "-inf" } else { "inf" }.into();
    }
    let shortest = format!("{v:e}");
    let (mantissa, exp) = shortest.split_once('e').unwrap();
    let exp: i64 = exp.parse().unwrap();
    if !(-4..16).contains(&exp) {
        return python_exponent(&shortest);
    }
    let fixed = format!("{v}");
    if fixed.contains('.') || mantissa.contains("inf") {
        fixed
    } else {
        format!("{fixed}.0")
    }
}

/// Python's `str(bool)`.
pub fn py_bool(b: bool) -> &'static str {
    if b {
        "True"
    } else {
        "False"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each expected string is what CPython 3.11 prints for `format(v, spec)`.
    #[test]
    fn format_specs_match_cpython() {
        let cases: &[(f64, &str, &str)] = &[
            (0.0158567404475242, ".4g", "0.01586"),
            (1.237e-05, ".4g", "1.237e-05"),
            (1e6, ".4g", "1e+06"),
            (100.0, ".4g", "100"),
            (0.0, ".4g", "0"),
            (-0.0, ".4g", "-0"),
            (1234.5, ".4g", "1234"),
            (12345.0, ".4g", "1.234e+04"),
            (0.00051177, ".2g", "0.00051"),
            (0.0070, ".2g", "0.007"),
            (0.0017, "+.2g", "+0.0017"),
            (-0.00057, "+.2g", "-0.00057"),
            (0.000834, "+.3g", "+0.000834"),
            (0.0001, ".4g", "0.0001"),
            (0.00001, ".4g", "1e-05"),
            (9.388e-07, ".3e", "9.388e-07"),
            (600000.0, ".2e", "6.00e+05"),
            (2.46, ".2e", "2.46e+00"),
            (2.5, ".0f", "2"),
            (3.5, ".0f", "4"),
            (312.4, ".0f", "312"),
            (0.99951, ".4f", "0.9995"),
            (f64::NAN, ".4g", "nan"),
            (f64::INFINITY, "+.2g", "+inf"),
            (9.9999, ".4g", "10"),
            (99999.0, ".4g", "1e+05"),
        ];
        for (v, spec, want) in cases {
            assert_eq!(format_spec(*v, spec), *want, "format({v}, {spec:?})");
        }
    }

    #[test]
    fn repr_matches_cpython() {
        for (v, want) in [
            (2.0, "2.0"),
            (0.25, "0.25"),
            (0.3, "0.3"),
            (1e-5, "1e-05"),
            (1.5e-5, "1.5e-05"),
            (0.0001, "0.0001"),
            (1e16, "1e+16"),
            (1e15, "1000000000000000.0"),
            (10.0, "10.0"),
            (12.5, "12.5"),
        ] {
            assert_eq!(repr(v), want, "repr({v})");
        }
    }

    #[test]
    fn cells_parse_as_python_float_does() {
        assert_eq!(parse(" 1.5 "), Some(1.5));
        assert_eq!(parse(""), None);
        assert_eq!(parse("abc"), None);
        assert!(parse("NaN").unwrap().is_nan());
        assert_eq!(parse("-inf"), Some(f64::NEG_INFINITY));
        assert_eq!(fmt(None, ".4g"), "-");
    }
}
