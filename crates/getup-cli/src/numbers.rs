//! Parsers for the command line's numbers: a value outside its range is refused by clap, with
//! the flag named, before any work starts.

fn number(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("`{s}` is not a finite number"))
    }
}

/// A finite number > 0 (minutes, seconds, friction, rates).
pub fn positive(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be > 0, got {s}"))
    }
}

/// A finite number >= 0 (ruggedness, push impulse, noise).
pub fn non_negative(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("must be >= 0, got {s}"))
    }
}

/// A share in (0, 1] (success rates).
pub fn share(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if x > 0.0 && x <= 1.0 {
        Ok(x)
    } else {
        Err(format!("must be in (0, 1], got {s}"))
    }
}

/// A whole number >= 1 (episodes, runs, environments).
pub fn count(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if n >= 1 {
        Ok(n)
    } else {
        Err(format!("must be at least 1, got {s}"))
    }
}

/// [`count`] as a u64.
pub fn count_u64(s: &str) -> Result<u64, String> {
    count(s).map(|n| n as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_numbers_are_refused() {
        assert_eq!(positive("2.5"), Ok(2.5));
        for bad in ["0", "-1", "nan", "inf", "x"] {
            assert!(positive(bad).is_err(), "{bad}");
        }
        assert_eq!(non_negative("0"), Ok(0.0));
        for bad in ["-0.1", "NaN", "-inf"] {
            assert!(non_negative(bad).is_err(), "{bad}");
        }
        assert_eq!(count("3"), Ok(3));
        for bad in ["0", "-2", "1.5"] {
            assert!(count(bad).is_err(), "{bad}");
        }
    }
}
