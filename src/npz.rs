//! A minimal writer of NumPy's `.npz` archives: what `np.savez` writes, for the arrays the
//! QP export needs.
//!
//! An `.npz` file is a ZIP archive with one `.npy` member per array. Members are *stored*
//! (ZIP method 0, no compression), as `np.savez` stores them; each `.npy` is format version
//! 1.0: the magic `\x93NUMPY`, version `1 0`, a little-endian u16 header length, a Python
//! dict literal `{'descr': ..., 'fortran_order': False, 'shape': (...), }` padded with
//! spaces to a multiple of 64 bytes and ended by `\n`, then the data in C order.
//!
//! Three kinds of entry ([`NpyArray`]): `float64` arrays (`'<f8'`), a 0-d unicode string
//! (`'<U{n}'`, UTF-32LE), and `None`. `np.savez(file, A=None)` stores `np.array(None)`, an
//! object array (`'|O'`) whose data is a pickle; here the data is the 4-byte pickle of
//! `None` (protocol 2). With `allow_pickle=False` (qpsolvers' `Problem.load`) NumPy refuses
//! any object array with `ValueError` before reading its data, which `Problem.load` turns
//! into `None`, exactly as for a file `np.savez` wrote.

/// One array of an `.npz` archive.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyArray<'a> {
    /// A `float64` array of `shape` (C order); `data.len()` must be the product of `shape`.
    F64 {
        /// The dimensions (empty for a 0-d array).
        shape: Vec<usize>,
        /// The entries in row-major order.
        data: &'a [f64],
    },
    /// A 0-d unicode string array (`np.array("...")`).
    Str(&'a str),
    /// `np.array(None)`, what `np.savez` stores for `None`.
    None,
}

/// The 4-byte pickle of `None`, protocol 2 (PROTO 2, NONE, STOP).
const PICKLED_NONE: &[u8] = b"\x80\x02N.";

/// The bytes of one `.npy` file (module docs). Errors when `data` does not fill `shape`.
pub fn npy_bytes(array: &NpyArray) -> Result<Vec<u8>, String> {
    let (descr, shape, body): (String, Vec<usize>, Vec<u8>) = match array {
        NpyArray::F64 { shape, data } => {
            let count: usize = shape.iter().product();
            if count != data.len() {
                return Err(format!("shape {shape:?} holds {count} entries, the data has {}", data.len()));
            }
            ("<f8".into(), shape.clone(), data.iter().flat_map(|v| v.to_le_bytes()).collect())
        }
        NpyArray::Str(s) => {
            (format!("<U{}", s.chars().count()), Vec::new(), s.chars().flat_map(|c| (c as u32).to_le_bytes()).collect())
        }
        NpyArray::None => ("|O".into(), Vec::new(), PICKLED_NONE.to_vec()),
    };
    let dims = match shape.len() {
        0 => String::new(),
        1 => format!("{},", shape[0]),
        _ => shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", "),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({dims}), }}");
    // magic (6) + version (2) + length (2) + header + '\n', a multiple of 64
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let len = u16::try_from(header.len()).map_err(|_| "npy header longer than 65535 bytes".to_string())?;
    let mut out = Vec::with_capacity(10 + header.len() + body.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&body);
    Ok(out)
}

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), the checksum of ZIP members.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// One stored ZIP member's local header (`central = false`) or central directory entry.
fn zip_header(central: bool, name: &str, crc: u32, size: u32, offset: u32) -> Vec<u8> {
    let mut h = Vec::with_capacity(46 + name.len());
    h.extend_from_slice(if central { &0x0201_4b50u32 } else { &0x0403_4b50u32 }.to_le_bytes().as_slice());
    if central {
        h.extend_from_slice(&20u16.to_le_bytes()); // version made by
    }
    // version needed, flags, method (stored), time, date (1980-01-01 00:00)
    for v in [20u16, 0, 0, 0, 0x21] {
        h.extend_from_slice(&v.to_le_bytes());
    }
    for v in [crc, size, size] {
        h.extend_from_slice(&v.to_le_bytes());
    }
    h.extend_from_slice(&(name.len() as u16).to_le_bytes());
    h.extend_from_slice(&0u16.to_le_bytes()); // extra field length
    if central {
        // comment length, disk number, internal attributes, external attributes, offset
        for v in [0u16, 0, 0] {
            h.extend_from_slice(&v.to_le_bytes());
        }
        h.extend_from_slice(&0u32.to_le_bytes());
        h.extend_from_slice(&offset.to_le_bytes());
    }
    h.extend_from_slice(name.as_bytes());
    h
}

/// The bytes of an `.npz` archive holding `entries` (name without `.npy`, array), in
/// order. Errors name the entry (data not filling its shape) or say the archive would pass
/// the 4 GiB of a ZIP without its 64-bit extension.
pub fn npz_bytes(entries: &[(&str, NpyArray)]) -> Result<Vec<u8>, String> {
    let too_big = || "archive larger than 4 GiB (ZIP64 is not written)".to_string();
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (name, array) in entries {
        let member = format!("{name}.npy");
        let data = npy_bytes(array).map_err(|e| format!("entry {name}: {e}"))?;
        let size = u32::try_from(data.len()).map_err(|_| too_big())?;
        let offset = u32::try_from(out.len()).map_err(|_| too_big())?;
        let crc = crc32(&data);
        out.extend_from_slice(&zip_header(false, &member, crc, size, offset));
        out.extend_from_slice(&data);
        central.extend_from_slice(&zip_header(true, &member, crc, size, offset));
    }
    let start = u32::try_from(out.len()).map_err(|_| too_big())?;
    let central_len = u32::try_from(central.len()).map_err(|_| too_big())?;
    let count = u16::try_from(entries.len()).map_err(|_| "more than 65535 entries".to_string())?;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    for v in [0u16, 0, count, count] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&central_len.to_le_bytes());
    out.extend_from_slice(&start.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes()); // comment length
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_of_the_standard_check_string() {
        // the check value of CRC-32/ISO-HDLC in every CRC catalogue
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn npy_header_is_padded_to_64_bytes_and_says_the_shape() {
        let data = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let b = npy_bytes(&NpyArray::F64 { shape: vec![2, 3], data: &data }).unwrap();
        let len = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + len) % 64, 0);
        let header = std::str::from_utf8(&b[10..10 + len]).unwrap();
        assert!(header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"), "{header}");
        assert!(header.ends_with('\n'));
        assert_eq!(b.len(), 10 + len + 48);
        assert_eq!(f64::from_le_bytes(b[10 + len + 40..].try_into().unwrap()), 6.0);
        let one = npy_bytes(&NpyArray::F64 { shape: vec![4], data: &data[..4] }).unwrap();
        let one_len = u16::from_le_bytes([one[8], one[9]]) as usize;
        assert!(std::str::from_utf8(&one[10..10 + one_len]).unwrap().contains("'shape': (4,)"));
        assert!(npy_bytes(&NpyArray::F64 { shape: vec![4], data: &data }).is_err());
    }

    #[test]
    fn a_unicode_string_is_utf32_and_none_is_an_object_array() {
        let b = npy_bytes(&NpyArray::Str("ab")).unwrap();
        let len = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert!(std::str::from_utf8(&b[10..10 + len]).unwrap().contains("'descr': '<U2'"));
        assert_eq!(&b[10 + len..], &[b'a', 0, 0, 0, b'b', 0, 0, 0]);
        let n = npy_bytes(&NpyArray::None).unwrap();
        assert!(std::str::from_utf8(&n[10..40]).unwrap().contains("'|O'"));
    }

    #[test]
    fn npz_ends_with_a_central_directory_counting_every_entry() {
        let z = npz_bytes(&[("q", NpyArray::F64 { shape: vec![1], data: &[2.0] }), ("A", NpyArray::None)]).unwrap();
        assert_eq!(&z[..4], &[0x50, 0x4b, 0x03, 0x04]);
        let end = &z[z.len() - 22..];
        assert_eq!(&end[..4], &[0x50, 0x4b, 0x05, 0x06]);
        assert_eq!(u16::from_le_bytes([end[10], end[11]]), 2);
        let start = u32::from_le_bytes(end[16..20].try_into().unwrap()) as usize;
        assert_eq!(&z[start..start + 4], &[0x50, 0x4b, 0x01, 0x02]);
    }
}
