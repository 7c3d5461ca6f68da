//! Deterministic zip archives: entries in the order given, one fixed timestamp, fixed
//! permissions and host system, deflate at a fixed level. The same files give the same bytes.

use model_description::UtcDateTime;
use std::io::{Cursor, Write};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, System, ZipWriter};

/// One file of an FMU.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmuFile {
    /// Path inside the archive, `/`-separated.
    pub name: String,
    /// Unix permission bits (0o644 or 0o755).
    pub mode: u32,
    /// Contents.
    pub data: Vec<u8>,
}

/// The timestamp written when `SOURCE_DATE_EPOCH` is not set.
pub const DEFAULT_TIME: (u16, u8, u8) = (2020, 1, 1);

/// The zip timestamp of every entry: `epoch` (SOURCE_DATE_EPOCH) clamped to the range a zip
/// can hold (1980-01-01 to 2107-12-31, even seconds), or 2020-01-01 00:00:00.
pub fn zip_time(epoch: Option<UtcDateTime>) -> DateTime {
    let fixed =
        || DateTime::from_date_and_time(DEFAULT_TIME.0, DEFAULT_TIME.1, DEFAULT_TIME.2, 0, 0, 0);
    let t = match epoch {
        None => fixed(),
        Some(t) if t.year < 1980 => DateTime::from_date_and_time(1980, 1, 1, 0, 0, 0),
        Some(t) if t.year > 2107 => DateTime::from_date_and_time(2107, 12, 31, 23, 59, 58),
        Some(t) => {
            DateTime::from_date_and_time(t.year as u16, t.month, t.day, t.hour, t.minute, t.second)
        }
    };
    // Every date above is in range by construction.
    t.unwrap_or_default()
}

/// The archive of `files`, in that order, every entry stamped `time`.
pub fn write_zip(files: &[FmuFile], time: DateTime) -> zip::result::ZipResult<Vec<u8>> {
    let mut w = ZipWriter::new(Cursor::new(Vec::new()));
    for f in files {
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .compression_level(Some(9))
            .last_modified_time(time)
            .unix_permissions(f.mode)
            .system(System::Unix)
            .large_file(f.data.len() as u64 >= u64::from(u32::MAX));
        w.start_file(f.name.as_str(), options)?;
        w.write_all(&f.data)?;
    }
    Ok(w.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn files() -> Vec<FmuFile> {
        vec![
            FmuFile {
                name: "modelDescription.xml".into(),
                mode: 0o644,
                data: b"<x/>".repeat(100),
            },
            FmuFile {
                name: "binaries/linux64/M.so".into(),
                mode: 0o755,
                data: (0..=255u8).cycle().take(70_000).collect(),
            },
            FmuFile {
                name: "documentation/index.html".into(),
                mode: 0o644,
                data: Vec::new(),
            },
        ]
    }

    #[test]
    fn same_files_same_bytes() {
        let a = write_zip(&files(), zip_time(None)).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1100));
        let b = write_zip(&files(), zip_time(None)).unwrap();
        assert_eq!(a, b);
        let c = write_zip(
            &files(),
            zip_time(Some(UtcDateTime::from_unix(1_700_000_000))),
        )
        .unwrap();
        assert_ne!(a, c, "the timestamp is in the archive");
    }

    #[test]
    fn entries_read_back_in_order_with_fixed_metadata() {
        let bytes = write_zip(&files(), zip_time(None)).unwrap();
        let mut z = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        let want = files();
        assert_eq!(z.len(), want.len());
        for (i, f) in want.iter().enumerate() {
            let mut e = z.by_index(i).unwrap();
            assert_eq!(e.name().unwrap(), f.name);
            assert_eq!(e.unix_mode().map(|m| m & 0o777), Some(f.mode));
            assert_eq!(e.compression(), CompressionMethod::Deflated);
            let t = e.last_modified().unwrap();
            assert_eq!(
                (
                    t.year(),
                    t.month(),
                    t.day(),
                    t.hour(),
                    t.minute(),
                    t.second()
                ),
                (2020, 1, 1, 0, 0, 0)
            );
            let mut data = Vec::new();
            e.read_to_end(&mut data).unwrap();
            assert_eq!(data, f.data);
        }
    }

    #[test]
    fn timestamps_from_epoch_are_clamped_to_zip_range() {
        let ymdhms = |t: DateTime| {
            (
                t.year(),
                t.month(),
                t.day(),
                t.hour(),
                t.minute(),
                t.second(),
            )
        };
        assert_eq!(
            ymdhms(zip_time(Some(UtcDateTime::from_unix(1_700_000_001)))),
            (2023, 11, 14, 22, 13, 20)
        );
        assert_eq!(
            ymdhms(zip_time(Some(UtcDateTime::from_unix(0)))),
            (1980, 1, 1, 0, 0, 0)
        );
        assert_eq!(
            ymdhms(zip_time(Some(UtcDateTime::from_unix(5_000_000_000)))),
            (2107, 12, 31, 23, 59, 58)
        );
        assert_eq!(ymdhms(zip_time(None)), (2020, 1, 1, 0, 0, 0));
    }
}
