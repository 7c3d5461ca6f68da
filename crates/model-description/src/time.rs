//! UTC calendar time from Unix seconds, without a date library, for `generationDateAndTime`
//! and the packager's zip timestamps (`SOURCE_DATE_EPOCH`, reproducible builds).

use std::fmt;

/// A UTC date and time, to the second.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct UtcDateTime {
    /// Year (proleptic Gregorian).
    pub year: i64,
    /// Month, 1..=12.
    pub month: u8,
    /// Day of month, 1..=31.
    pub day: u8,
    /// Hour, 0..=23.
    pub hour: u8,
    /// Minute, 0..=59.
    pub minute: u8,
    /// Second, 0..=59.
    pub second: u8,
}

impl UtcDateTime {
    /// The UTC time `secs` seconds after 1970-01-01T00:00:00Z (negative: before).
    pub fn from_unix(secs: i64) -> Self {
        let days = secs.div_euclid(86_400);
        let rem = secs.rem_euclid(86_400);
        // Howard Hinnant's civil_from_days.
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z.rem_euclid(146_097); // [0, 146096]
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
        let mp = (5 * doy + 2) / 153; // [0, 11]
        let day = (doy - (153 * mp + 2) / 5 + 1) as u8;
        let month = if mp < 10 { mp + 3 } else { mp - 9 } as u8;
        let year = yoe + era * 400 + i64::from(month <= 2);
        UtcDateTime {
            year,
            month,
            day,
            hour: (rem / 3600) as u8,
            minute: (rem % 3600 / 60) as u8,
            second: (rem % 60) as u8,
        }
    }

    /// `SOURCE_DATE_EPOCH` as a time: `Ok(None)` when unset, an error text when it is set
    /// but not an integer number of seconds.
    pub fn source_date_epoch() -> Result<Option<Self>, String> {
        match std::env::var("SOURCE_DATE_EPOCH") {
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(std::env::VarError::NotUnicode(v)) => {
                Err(format!("SOURCE_DATE_EPOCH={v:?} is not an integer"))
            }
            Ok(v) => v
                .trim()
                .parse::<i64>()
                .map(|s| Some(Self::from_unix(s)))
                .map_err(|_| format!("SOURCE_DATE_EPOCH={v:?} is not an integer")),
        }
    }
}

/// `xs:dateTime` in UTC: `2024-05-01T12:00:00Z`.
impl fmt::Display for UtcDateTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }
}

#[cfg(test)]
mod tests {
    use super::UtcDateTime;

    #[test]
    fn known_dates() {
        assert_eq!(
            UtcDateTime::from_unix(0).to_string(),
            "1970-01-01T00:00:00Z"
        );
        assert_eq!(
            UtcDateTime::from_unix(951_782_400).to_string(),
            "2000-02-29T00:00:00Z"
        );
        assert_eq!(
            UtcDateTime::from_unix(1_700_000_000).to_string(),
            "2023-11-14T22:13:20Z"
        );
        assert_eq!(
            UtcDateTime::from_unix(315_532_800).to_string(),
            "1980-01-01T00:00:00Z"
        );
        assert_eq!(
            UtcDateTime::from_unix(-1).to_string(),
            "1969-12-31T23:59:59Z"
        );
        assert_eq!(
            UtcDateTime::from_unix(4_102_444_799).to_string(),
            "2099-12-31T23:59:59Z"
        );
    }

    #[test]
    fn every_day_is_consecutive() {
        // Walk 1900..2200 day by day: each date follows the previous one.
        let mut prev = UtcDateTime::from_unix(-2_208_988_800); // 1900-01-01
        assert_eq!((prev.year, prev.month, prev.day), (1900, 1, 1));
        for d in 1..(300 * 366) {
            let t = UtcDateTime::from_unix(-2_208_988_800 + d * 86_400);
            assert!(t > prev);
            let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
            let len = [
                31,
                28 + u8::from(leap(prev.year)),
                31,
                30,
                31,
                30,
                31,
                31,
                30,
                31,
                30,
                31,
            ][prev.month as usize - 1];
            if prev.day < len {
                assert_eq!(
                    (t.year, t.month, t.day),
                    (prev.year, prev.month, prev.day + 1)
                );
            } else if prev.month < 12 {
                assert_eq!((t.year, t.month, t.day), (prev.year, prev.month + 1, 1));
            } else {
                assert_eq!((t.year, t.month, t.day), (prev.year + 1, 1, 1));
            }
            prev = t;
        }
    }
}
