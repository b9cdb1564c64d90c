//! Values with units on the command line: `33`, `33m/s`, `0.5mm`, `100us`, `1e4/s`.

/// A physical dimension a value may carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// m/s (also km/s).
    Velocity,
    /// m (also mm, um, cm).
    Length,
    /// s (also ms, us, µs, ns).
    Time,
    /// 1/s.
    Rate,
    /// Pa (also MPa; a bare number is GPa).
    Stress,
}

/// Parse `text` as a value of `unit`, into SI. A bare number is taken in the unit's
/// customary CLI scale: m/s, mm, µs, 1/s, GPa.
pub fn parse(text: &str, unit: Unit) -> Result<f64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| {
            !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')
        })
        .unwrap_or(t.len());
    // an exponent 'e' followed by a non-digit is a unit letter, not an exponent
    let (num, suffix) = t.split_at(split);
    let v: f64 = num.parse().map_err(|_| format!("`{text}`: not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{text}`: must be finite"));
    }
    let suffix = suffix.trim();
    let scale = match (unit, suffix) {
        (Unit::Velocity, "" | "m/s") => 1.0,
        (Unit::Velocity, "km/s") => 1e3,
        (Unit::Length, "" | "mm") => 1e-3,
        (Unit::Length, "m") => 1.0,
        (Unit::Length, "cm") => 1e-2,
        (Unit::Length, "um" | "µm") => 1e-6,
        (Unit::Time, "" | "us" | "µs") => 1e-6,
        (Unit::Time, "s") => 1.0,
        (Unit::Time, "ms") => 1e-3,
        (Unit::Time, "ns") => 1e-9,
        (Unit::Rate, "" | "/s" | "1/s") => 1.0,
        (Unit::Stress, "" | "GPa") => 1e9,
        (Unit::Stress, "MPa") => 1e6,
        (Unit::Stress, "Pa") => 1.0,
        _ => {
            let allowed = match unit {
                Unit::Velocity => "m/s, km/s",
                Unit::Length => "mm, m, cm, um",
                Unit::Time => "us, ms, ns, s",
                Unit::Rate => "/s",
                Unit::Stress => "GPa, MPa, Pa",
            };
            return Err(format!(
                "`{text}`: unknown unit `{suffix}` (allowed: {allowed})"
            ));
        }
    };
    Ok(v * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units() {
        assert_eq!(parse("33", Unit::Velocity).unwrap(), 33.0);
        assert_eq!(parse("33m/s", Unit::Velocity).unwrap(), 33.0);
        assert!((parse("0.5mm", Unit::Length).unwrap() - 5e-4).abs() < 1e-18);
        assert!((parse("100us", Unit::Time).unwrap() - 1e-4).abs() < 1e-18);
        assert_eq!(parse("1e4/s", Unit::Rate).unwrap(), 1e4);
        assert_eq!(parse("3GPa", Unit::Stress).unwrap(), 3e9);
        assert_eq!(parse("3", Unit::Stress).unwrap(), 3e9);
        assert_eq!(parse("2500MPa", Unit::Stress).unwrap(), 2.5e9);
        assert!((parse("2.5e-1mm", Unit::Length).unwrap() - 2.5e-4).abs() < 1e-18);
        assert!(parse("33 furlongs", Unit::Velocity).is_err());
        assert!(parse("fast", Unit::Velocity).is_err());
        assert!(parse("1e999", Unit::Velocity).is_err());
    }
}
