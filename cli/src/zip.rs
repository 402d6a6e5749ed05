//! A ZIP archive writer, enough for an FMU: deflated entries, no
//! encryption, no ZIP64 (each entry and the whole below 4 GiB).

use std::io::Write;

/// An archive being written in memory.
#[derive(Default)]
pub struct Zip {
    bytes: Vec<u8>,
    central: Vec<u8>,
    entries: u16,
}

/// Why an entry could not be added.
#[derive(Debug, thiserror::Error)]
pub enum ZipError {
    /// Past what an archive without ZIP64 holds.
    #[error("{0}: too large for a ZIP archive without ZIP64 (4 GiB, 65535 entries)")]
    TooLarge(String),
    /// The compressor failed.
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
}

impl Zip {
    /// Adds the file `name` (a `/`-separated path) holding `data`; `executable`
    /// sets its Unix mode 755 (else 644).
    pub fn add(&mut self, name: &str, data: &[u8], executable: bool) -> Result<(), ZipError> {
        let too_large = || ZipError::TooLarge(name.to_string());
        let mut deflate = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        let packed = deflate.write_all(data).and_then(|_| deflate.finish()).map_err(|e| ZipError::Io(name.to_string(), e))?;
        let (size, packed_size) =
            (u32::try_from(data.len()).map_err(|_| too_large())?, u32::try_from(packed.len()).map_err(|_| too_large())?);
        let offset = u32::try_from(self.bytes.len()).map_err(|_| too_large())?;
        let name_len = u16::try_from(name.len()).map_err(|_| too_large())?;
        self.entries = self.entries.checked_add(1).ok_or_else(too_large)?;
        let crc = crc32fast::hash(data);
        // Version 2.0, UTF-8 names (bit 11), deflate (8), 1980-01-01 00:00.
        let common = |v: &mut Vec<u8>| {
            for x in [20u16, 0x0800, 8, 0, 0x21] {
                v.extend_from_slice(&x.to_le_bytes());
            }
            for x in [crc, packed_size, size] {
                v.extend_from_slice(&x.to_le_bytes());
            }
            v.extend_from_slice(&name_len.to_le_bytes());
            v.extend_from_slice(&0u16.to_le_bytes());
        };
        self.bytes.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        common(&mut self.bytes);
        self.bytes.extend_from_slice(name.as_bytes());
        self.bytes.extend_from_slice(&packed);
        let c = &mut self.central;
        c.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        c.extend_from_slice(&((3u16 << 8) | 20).to_le_bytes()); // made by Unix, 2.0
        common(c);
        let mode: u32 = if executable { 0o100755 } else { 0o100644 };
        for x in [0u16, 0, 0] {
            c.extend_from_slice(&x.to_le_bytes()); // comment length, disk, internal attributes
        }
        c.extend_from_slice(&(mode << 16).to_le_bytes());
        c.extend_from_slice(&offset.to_le_bytes());
        c.extend_from_slice(name.as_bytes());
        Ok(())
    }

    /// The archive's bytes.
    pub fn finish(mut self) -> Result<Vec<u8>, ZipError> {
        let too_large = || ZipError::TooLarge("the archive".into());
        let offset = u32::try_from(self.bytes.len()).map_err(|_| too_large())?;
        let size = u32::try_from(self.central.len()).map_err(|_| too_large())?;
        self.bytes.append(&mut self.central);
        self.bytes.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        for x in [0u16, 0, self.entries, self.entries] {
            self.bytes.extend_from_slice(&x.to_le_bytes());
        }
        self.bytes.extend_from_slice(&size.to_le_bytes());
        self.bytes.extend_from_slice(&offset.to_le_bytes());
        self.bytes.extend_from_slice(&0u16.to_le_bytes());
        Ok(self.bytes)
    }
}
