//! Cutting received bytes into sentences and telegrams: one UDP datagram (plain NMEA, an
//! IEC 61162-450 datagram with its `UdPbC\0` header, or binary telegrams), or the next bytes of
//! a serial line or a file, where a sentence or telegram can straddle two reads.

use std::ops::Range;

use crate::binary::{EM3000_LEN, SEAPATH23_HEADER, SEAPATH23_LEN, em3000_start};
use crate::reading::{Kind, Rejected};

/// The IEC 61162-450 datagram header.
pub const IEC_450_HEADER: &[u8] = b"UdPbC\0";
/// Longest sentence accepted (IEC 61162-1 allows 82 characters; tag blocks add up to 80 more).
pub const MAX_LINE: usize = 1024;

/// A piece of the input: its kind and where it lies.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Piece {
    /// An NMEA sentence (with its tag block; without the line end).
    Text(Range<usize>),
    Seapath23(Range<usize>),
    Em3000(Range<usize>),
}

fn starts_text(b: u8) -> bool {
    matches!(b, b'$' | b'!' | b'\\')
}

/// Whether a sentence or telegram may start at `i` (the last byte of a buffer more will follow:
/// whether one may start there once it has).
fn starts_anything(buf: &[u8], i: usize, at_end: bool) -> bool {
    starts_text(buf[i])
        || buf[i..].starts_with(&SEAPATH23_HEADER)
        || buf[i..].starts_with(IEC_450_HEADER)
        || (i + 1 < buf.len() && em3000_start(buf[i], buf[i + 1]))
        || (i + 1 == buf.len() && !at_end && could_start_binary(buf[i]))
}

fn could_start_binary(b: u8) -> bool {
    b == SEAPATH23_HEADER[0] || em3000_start(b, 0x90) || b == IEC_450_HEADER[0]
}

/// Cuts `buf` into pieces. `at_end`: nothing follows (a datagram, or the end of a file), so a
/// piece cut short is one; otherwise the incomplete tail is left for the next call. Returns
/// the pieces (or the rejections of what was not one) and how many bytes were used.
pub fn split(buf: &[u8], at_end: bool) -> (Vec<Result<Piece, Rejected>>, usize) {
    let mut out = Vec::new();
    let mut i = 0;
    while i < buf.len() {
        let rest = &buf[i..];
        if rest.starts_with(IEC_450_HEADER) {
            i += IEC_450_HEADER.len();
        } else if matches!(buf[i], b'\r' | b'\n' | b' ' | b'\t') {
            i += 1;
        } else if starts_text(buf[i]) {
            match rest.iter().position(|&b| b == b'\n' || b == b'\r') {
                Some(n) if n <= MAX_LINE => {
                    out.push(Ok(Piece::Text(i..i + n)));
                    i += n + 1;
                }
                None if rest.len() <= MAX_LINE && at_end => {
                    // A datagram's last sentence often has no line end.
                    out.push(Ok(Piece::Text(i..buf.len())));
                    i = buf.len();
                }
                None if rest.len() <= MAX_LINE => break,
                _ => {
                    out.push(Err(Rejected::new(
                        Kind::Garbled,
                        format!("a line of more than {MAX_LINE} characters"),
                    )));
                    i += 1;
                    while i < buf.len() && !starts_anything(buf, i, at_end) {
                        i += 1;
                    }
                }
            }
        } else if let Some((len, piece)) = binary(rest) {
            if rest.len() >= len {
                out.push(Ok(piece(i..i + len)));
                i += len;
            } else if at_end {
                out.push(Err(Rejected::new(
                    Kind::Truncated,
                    format!("a binary telegram of {} bytes, cut at {}", len, rest.len()),
                )));
                i = buf.len();
            } else {
                break;
            }
        } else if rest.len() < IEC_450_HEADER.len() && !at_end && IEC_450_HEADER.starts_with(rest) {
            break; // the start of an IEC 61162-450 header, the rest to come
        } else if rest.len() == 1 && !at_end && could_start_binary(buf[i]) {
            break; // the first byte of a telegram, the rest to come
        } else {
            let start = i;
            i += 1;
            while i < buf.len() && !starts_anything(buf, i, at_end) {
                i += 1;
            }
            out.push(Err(Rejected::new(
                Kind::Garbled,
                format!(
                    "{} bytes that are neither a sentence nor a telegram",
                    i - start
                ),
            )));
        }
    }
    (out, i)
}

/// A telegram's length and the piece its bytes make.
type Telegram = (usize, fn(Range<usize>) -> Piece);

/// The binary telegram `rest` starts with, if any.
fn binary(rest: &[u8]) -> Option<Telegram> {
    if rest.starts_with(&SEAPATH23_HEADER) {
        Some((SEAPATH23_LEN, Piece::Seapath23))
    } else if rest.len() >= 2 && em3000_start(rest[0], rest[1]) {
        Some((EM3000_LEN, Piece::Em3000))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stream_is_cut_the_same_in_any_reads() {
        let mut stream = b"$GPHDT,123.45,T*3F\r\n\xAA\x51".to_vec();
        stream.extend([0u8; 42]);
        stream.extend(b"junk#\x90\x90\x01\x02\x03\x04\x05\x06\x07\x08$GPROT,1.0,A*31\r\n");
        let (whole, used) = split(&stream, true);
        assert_eq!(used, stream.len());
        let kinds: Vec<_> = whole
            .iter()
            .map(|p| match p {
                Ok(Piece::Text(_)) => "text",
                Ok(Piece::Seapath23(_)) => "s23",
                Ok(Piece::Em3000(_)) => "em",
                Err(_) => "junk",
            })
            .collect();
        assert_eq!(kinds, ["text", "s23", "junk", "em", "text"], "{whole:?}");
        // Fed in pieces of every size, the same pieces come out.
        for chunk in 1..stream.len() {
            let (mut buf, mut got) = (Vec::new(), Vec::new());
            let mut offset = 0;
            for c in stream.chunks(chunk) {
                buf.extend_from_slice(c);
                let (pieces, used) = split(&buf, false);
                got.extend(pieces.into_iter().map(|p| p.map(|p| shift(p, offset))));
                buf.drain(..used);
                offset += used;
            }
            let (pieces, _) = split(&buf, true);
            got.extend(pieces.into_iter().map(|p| p.map(|p| shift(p, offset))));
            let ok = |v: &[Result<Piece, Rejected>]| {
                v.iter().filter_map(|p| p.clone().ok()).collect::<Vec<_>>()
            };
            assert_eq!(ok(&got), ok(&whole), "chunks of {chunk}");
        }
    }

    fn shift(p: Piece, by: usize) -> Piece {
        let s = |r: Range<usize>| r.start + by..r.end + by;
        match p {
            Piece::Text(r) => Piece::Text(s(r)),
            Piece::Seapath23(r) => Piece::Seapath23(s(r)),
            Piece::Em3000(r) => Piece::Em3000(s(r)),
        }
    }

    #[test]
    fn an_iec_450_datagram_loses_its_header() {
        let d = b"UdPbC\0\\s:GP0001,n:12*3B\\$GPHDT,1.0,T*2B\r\n";
        let (p, _) = split(d, true);
        assert_eq!(p, vec![Ok(Piece::Text(6..d.len() - 2))]);
    }
}
