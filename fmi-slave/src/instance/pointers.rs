//! The master's pointers as slices and strings, checked for null and length; the resource URI as a path.

use super::*;

/// A slice from a C array, refusing a null pointer when there are elements and absurd lengths.
///
/// # Safety
/// If `pointer` is non-null it must point at `len` readable elements.
pub(super) unsafe fn slice_in<'a, T>(
    pointer: *const T,
    len: usize,
    what: &str,
) -> Result<&'a [T], CallError> {
    if len == 0 {
        return Ok(&[]);
    }
    if pointer.is_null() {
        return Err(Refused(format!(
            "{what} is a null pointer but {len} values were announced"
        )));
    }
    if len > MAX_VALUES_PER_CALL {
        return Err(Refused(format!(
            "{len} values in one call is more than {MAX_VALUES_PER_CALL}"
        )));
    }
    // SAFETY: non-null and the caller promises `len` elements.
    Ok(unsafe { std::slice::from_raw_parts(pointer, len) })
}

/// A mutable slice from a C array (see [`slice_in`]).
///
/// # Safety
/// If `pointer` is non-null it must point at `len` writable elements.
pub(super) unsafe fn slice_out<'a, T>(
    pointer: *mut T,
    len: usize,
    what: &str,
) -> Result<&'a mut [T], CallError> {
    if len == 0 {
        return Ok(&mut []);
    }
    if pointer.is_null() {
        return Err(Refused(format!(
            "{what} is a null pointer but {len} values were announced"
        )));
    }
    if len > MAX_VALUES_PER_CALL {
        return Err(Refused(format!(
            "{len} values in one call is more than {MAX_VALUES_PER_CALL}"
        )));
    }
    // SAFETY: non-null and the caller promises `len` writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(pointer, len) })
}

/// A Rust string from a C string argument.
///
/// # Safety
/// `pointer` must be null or a NUL-terminated string.
pub(super) unsafe fn str_in<'a>(pointer: *const c_char, what: &str) -> Result<&'a str, String> {
    if pointer.is_null() {
        return Err(format!("{what} is a null pointer"));
    }
    // SAFETY: non-null and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(pointer) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

/// The folder a `file:` URI names (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`), with `%XX`
/// escapes decoded.
pub(super) fn path_from_file_uri(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        let slash = after.find('/')?;
        let host = &after[..slash];
        if !host.is_empty() && host != "localhost" {
            return None;
        }
        &after[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            decoded.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            decoded.push(bytes[i]);
            i += 1;
        }
    }
    let path = String::from_utf8(decoded).ok()?;
    if cfg!(windows) {
        Some(PathBuf::from(without_slash_before_drive(&path)))
    } else {
        Some(PathBuf::from(path))
    }
}

/// `C:/a/b` of a URI's `/C:/a/b` (RFC 8089: `file:///C:/a/b` is the Windows path `C:/a/b`); other paths as they
/// are. Without it, Windows reads `/C:/a/b` as a folder `C:` under the current drive's root.
pub(super) fn without_slash_before_drive(path: &str) -> &str {
    let bytes = path.as_bytes();
    let drive = bytes.len() >= 3
        && bytes[0] == b'/'
        && bytes[1].is_ascii_alphabetic()
        && bytes[2] == b':'
        && (bytes.len() == 3 || bytes[3] == b'/' || bytes[3] == b'\\');
    if drive {
        &path[1..]
    } else {
        path
    }
}
