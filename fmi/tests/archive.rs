//! The FMU archive: what the writer writes the reader reads back, and the
//! archives the reader refuses. (Python's zipfile reads the writer's
//! archives, and the reader Python's: tests/fmu.rs.)

use fmi::archive::{ExtractError, Zip, entries, extract};

fn archive(files: &[(&str, &[u8], bool)]) -> Vec<u8> {
    let mut z = Zip::default();
    for (name, data, x) in files {
        z.add(name, data, *x).unwrap();
    }
    z.finish().unwrap()
}

#[test]
fn what_is_written_is_read_back_in_order() {
    let big: Vec<u8> = (0..200_000u32).map(|i| (i * 7919 % 251) as u8).collect();
    let bytes =
        archive(&[("modelDescription.xml", b"<x/>", false), ("binaries/x86_64-linux/m.so", &big, true), ("resources/empty", b"", false)]);
    let read = entries(&bytes).unwrap();
    assert_eq!(read.len(), 3);
    assert_eq!(read[0], ("modelDescription.xml".to_string(), b"<x/>".to_vec()));
    assert_eq!(read[1].0, "binaries/x86_64-linux/m.so");
    assert_eq!(read[1].1, big);
    assert!(read[2].1.is_empty());
    // Deflated: the repetitive content takes less room than itself.
    assert!(bytes.len() < big.len() / 2, "{} bytes for {}", bytes.len(), big.len());
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fmi-extract");
    let _ = std::fs::remove_dir_all(&dir);
    extract(&bytes, &dir).unwrap();
    assert_eq!(std::fs::read(dir.join("binaries/x86_64-linux/m.so")).unwrap(), big);
}

#[test]
fn a_damaged_archive_or_an_entry_leaving_the_directory_is_refused() {
    assert!(matches!(entries(b"not a zip at all"), Err(ExtractError::NotZip(_))));
    let bytes = archive(&[("a.txt", b"hello hello hello hello", false)]);
    // A flipped bit in the compressed data: inflating fails or the CRC does not match.
    let mut bad = bytes.clone();
    bad[30 + "a.txt".len() + 2] ^= 0x10;
    assert!(matches!(entries(&bad), Err(ExtractError::Entry { .. })), "{:?}", entries(&bad));
    // Cut short: no end record.
    assert!(matches!(entries(&bytes[..bytes.len() - 10]), Err(ExtractError::NotZip(_))));
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fmi-slip");
    for name in ["../outside", "/etc/outside", "resources/../../outside"] {
        let e = extract(&archive(&[(name, b"x", false)]), &dir).unwrap_err();
        assert!(e.to_string().contains("outside the archive's directory"), "{name}: {e}");
    }
}
