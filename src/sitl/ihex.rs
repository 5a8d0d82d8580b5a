//! Intel HEX images (what avrdude and the Arduino IDE write, and how
//! Debian ships the Mega's stk500v2 bootloader), parsed into the bytes and
//! the flash addresses they go to. Pure: no emulator here.
//!
//! In: the file's text. Out: contiguous chunks (address, bytes), in file
//! order, or an [`IhexError`] naming the line.

/// Why an image was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IhexError {
    #[error("line {line}: {why}")]
    Line { line: usize, why: String },
    #[error("no end-of-file record")]
    NoEnd,
}

/// One run of bytes at consecutive addresses.
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk {
    pub address: u32,
    pub bytes: Vec<u8>,
}

/// Parses an image: data records (00), end of file (01), extended segment
/// (02) and extended linear (04) addresses; start records (03, 05) are
/// ignored. Adjacent records are joined into one chunk.
pub fn parse(text: &str) -> Result<Vec<Chunk>, IhexError> {
    let mut chunks: Vec<Chunk> = Vec::new();
    let mut base: u32 = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let bad = |why: &str| IhexError::Line {
            line,
            why: why.to_string(),
        };
        let rec = raw.trim();
        if rec.is_empty() {
            continue;
        }
        let hex = rec
            .strip_prefix(':')
            .ok_or_else(|| bad("does not start with ':'"))?;
        if hex.len() % 2 != 0 || hex.len() < 10 {
            return Err(bad("too short or an odd number of digits"));
        }
        let bytes = (0..hex.len())
            .step_by(2)
            .map(|k| u8::from_str_radix(&hex[k..k + 2], 16))
            .collect::<Result<Vec<u8>, _>>()
            .map_err(|_| bad("not hexadecimal"))?;
        let n = bytes[0] as usize;
        if bytes.len() != n + 5 {
            return Err(bad("its length byte does not match"));
        }
        if bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b)) != 0 {
            return Err(bad("bad checksum"));
        }
        let offset = u16::from_be_bytes([bytes[1], bytes[2]]) as u32;
        let data = &bytes[4..4 + n];
        match bytes[3] {
            0x00 => {
                let address = base + offset;
                match chunks.last_mut() {
                    Some(c) if c.address + c.bytes.len() as u32 == address => {
                        c.bytes.extend_from_slice(data)
                    }
                    _ => chunks.push(Chunk {
                        address,
                        bytes: data.to_vec(),
                    }),
                }
            }
            0x01 => return Ok(chunks),
            0x02 if n == 2 => base = (u16::from_be_bytes([data[0], data[1]]) as u32) << 4,
            0x04 if n == 2 => base = (u16::from_be_bytes([data[0], data[1]]) as u32) << 16,
            0x03 | 0x05 => {}
            t => return Err(bad(&format!("record type {t:#04x} with {n} bytes"))),
        }
    }
    Err(IhexError::NoEnd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_and_joined_records() {
        let text = ":020000023000CC\n:02E000000D947D\n:02E002000D947B\n:00000001FF\n";
        let c = parse(text).unwrap();
        assert_eq!(
            c,
            vec![Chunk {
                address: 0x3E000,
                bytes: vec![0x0D, 0x94, 0x0D, 0x94]
            }]
        );
    }

    #[test]
    fn refusals_name_the_line() {
        assert_eq!(
            parse(":020000023000CD\n:00000001FF\n").unwrap_err(),
            IhexError::Line {
                line: 1,
                why: "bad checksum".into()
            }
        );
        assert!(matches!(
            parse("hello\n"),
            Err(IhexError::Line { line: 1, .. })
        ));
        assert_eq!(parse(":02E000000D947D\n").unwrap_err(), IhexError::NoEnd);
    }
}
