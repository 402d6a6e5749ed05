//! The FMU's ZIP container: written ([`Zip`]: deflated entries) and read
//! ([`extract`]: stored or deflated entries, checked against their CRC).
//! No encryption, no ZIP64 (each entry and the whole below 4 GiB).

use std::io::{Read, Write};
use std::path::{Component, Path};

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

/// Why an archive could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ExtractError {
    /// Not a ZIP archive, or a damaged one.
    #[error("not a ZIP archive (an FMU is one): {0}")]
    NotZip(&'static str),
    /// An entry this reader does not take.
    #[error("entry {name}: {what}")]
    Entry {
        /// The entry's name.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// Writing the extracted files.
    #[error("extracting into {0}: {1}")]
    Io(String, std::io::Error),
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    b.get(at..at + 2).map(|s| u16::from_le_bytes([s[0], s[1]]))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// The entries of the archive `bytes`: name and content, in order.
pub fn entries(bytes: &[u8]) -> Result<Vec<(String, Vec<u8>)>, ExtractError> {
    const EOCD: u32 = 0x0605_4b50;
    let floor = bytes.len().saturating_sub(22 + 65_535);
    let eocd = (floor..=bytes.len().saturating_sub(22))
        .rev()
        .find(|&i| u32_at(bytes, i) == Some(EOCD))
        .ok_or(ExtractError::NotZip("no end-of-central-directory record"))?;
    let bad = ExtractError::NotZip;
    let count = u16_at(bytes, eocd + 10).ok_or(bad("truncated"))? as usize;
    let mut at = u32_at(bytes, eocd + 16).ok_or(bad("truncated"))? as usize;
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        if u32_at(bytes, at) != Some(0x0201_4b50) {
            return Err(bad("a damaged central directory"));
        }
        let field16 = |o| u16_at(bytes, at + o).ok_or(bad("truncated"));
        let field32 = |o| u32_at(bytes, at + o).ok_or(bad("truncated"));
        let (flags, method, crc) = (field16(8)?, field16(10)?, field32(16)?);
        let (packed, size) = (field32(20)? as usize, field32(24)? as usize);
        let (name_len, extra_len, comment_len) = (field16(28)? as usize, field16(30)? as usize, field16(32)? as usize);
        let local = field32(42)? as usize;
        let name = bytes.get(at + 46..at + 46 + name_len).ok_or(bad("truncated"))?;
        let name = String::from_utf8_lossy(name).into_owned();
        at += 46 + name_len + extra_len + comment_len;
        let entry = |what: &str| ExtractError::Entry { name: name.clone(), what: what.to_string() };
        if flags & 1 != 0 {
            return Err(entry("encrypted"));
        }
        if packed == 0xFFFF_FFFF || size == 0xFFFF_FFFF {
            return Err(entry("ZIP64 (over 4 GiB) is not read"));
        }
        if u32_at(bytes, local) != Some(0x0403_4b50) {
            return Err(entry("no local header where the directory points"));
        }
        let start = local
            + 30
            + u16_at(bytes, local + 26).ok_or(bad("truncated"))? as usize
            + u16_at(bytes, local + 28).ok_or(bad("truncated"))? as usize;
        let data = bytes.get(start..start + packed).ok_or_else(|| entry("truncated"))?;
        let content = match method {
            0 => data.to_vec(),
            8 => {
                let mut v = Vec::with_capacity(size);
                flate2::read::DeflateDecoder::new(data)
                    .take(size as u64 + 1)
                    .read_to_end(&mut v)
                    .map_err(|e| entry(&format!("inflating: {e}")))?;
                v
            }
            m => return Err(entry(&format!("compression method {m} (only stored and deflated are read)"))),
        };
        if content.len() != size || crc32fast::hash(&content) != crc {
            return Err(entry("its content does not match its size and CRC-32 (a damaged archive)"));
        }
        out.push((name, content));
    }
    Ok(out)
}

/// Extracts the archive `bytes` into the directory `dir` (created). An
/// entry whose name leaves `dir` (absolute, or with `..`) is refused.
pub fn extract(bytes: &[u8], dir: &Path) -> Result<(), ExtractError> {
    let io = |e| ExtractError::Io(dir.display().to_string(), e);
    for (name, content) in entries(bytes)? {
        let relative = Path::new(&name);
        if !relative.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir)) {
            return Err(ExtractError::Entry { name, what: "a path outside the archive's directory".into() });
        }
        let path = dir.join(relative);
        if name.ends_with('/') {
            std::fs::create_dir_all(&path).map_err(io)?;
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        std::fs::write(&path, content).map_err(io)?;
    }
    Ok(())
}
