//! Reading a file a user names (a scenario, a URDF): a regular file of at
//! most a given size, read once. A device (`/dev/zero`, which would be read
//! for ever), a FIFO (which would block), a directory or a socket is refused
//! from its type before it is opened; a file swapped for one of them between
//! that look and the open is refused too (the open does not block, and the
//! opened file's type is checked again).

use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// The text of `path`, a regular UTF-8 file of at most `max` bytes; `what`
/// names the kind of file in the size error (`"a scenario"`). The error
/// says why, without the path (the caller names it).
pub fn read_regular(path: &Path, max: u64, what: &str) -> Result<String, String> {
    let cannot = |e: std::io::Error| format!("cannot read: {e}");
    let too_large = || format!("larger than the {} MiB {what} may have", max >> 20);
    // stat follows links and opens nothing: a FIFO cannot block here.
    let meta = std::fs::metadata(path).map_err(cannot)?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > max {
        return Err(too_large());
    }
    let file = std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK).open(path).map_err(cannot)?;
    if !file.metadata().map_err(cannot)?.is_file() {
        return Err("not a regular file".into());
    }
    let mut text = String::new();
    file.take(max + 1).read_to_string(&mut text).map_err(cannot)?;
    if text.len() as u64 > max {
        return Err(too_large());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_directories_and_large_files_are_refused() {
        assert_eq!(read_regular(Path::new("/dev/zero"), 1 << 20, "a test"), Err("not a regular file".into()));
        assert_eq!(read_regular(Path::new("/"), 1 << 20, "a test"), Err("not a regular file".into()));
        let f = std::env::temp_dir().join(format!("plant-bounded-{}", std::process::id()));
        std::fs::write(&f, vec![b'x'; (1 << 20) + 1]).unwrap();
        assert_eq!(read_regular(&f, 1 << 20, "a test"), Err("larger than the 1 MiB a test may have".into()));
        std::fs::write(&f, "ok").unwrap();
        assert_eq!(read_regular(&f, 1 << 20, "a test"), Ok("ok".into()));
        std::fs::remove_file(&f).unwrap();
    }
}
