//! CDR encoding with the 4-byte encapsulation header, on top of `cdr-encoding` (the serde CDR
//! crate `ros2-client` uses), and the serde adapters that make its output match ROS 2's bytes.
//!
//! Alignment is relative to the first byte after the header: each primitive is padded to its own
//! size (8 for `float64`), strings are a `u32` length counting the NUL, the bytes and the NUL,
//! sequences a `u32` count and their elements, fixed arrays their elements alone.

use byteorder::{BigEndian, LittleEndian};
use serde::de::{self, DeserializeOwned, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeTuple, Serializer};
use serde::{Deserialize, Serialize};

/// Plain CDR, big endian (encapsulation identifier `00 00`).
const CDR_BE: [u8; 2] = [0x00, 0x00];
/// Plain CDR, little endian (encapsulation identifier `00 01`), what ROS 2 publishes on x86/ARM.
const CDR_LE: [u8; 2] = [0x00, 0x01];

/// A ROS 2 message type: its serde layout is the `.msg` field order, and it knows its names.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// The ROS 2 type name, as `ros2 topic info` shows it: `sensor_msgs/msg/Image`.
    const ROS_TYPE: &'static str;
    /// The DDS type name on the wire: `sensor_msgs::msg::dds_::Image_`.
    const DDS_TYPE: &'static str;
}

/// Implements [`RosMessage`] for `$ty` as `$pkg/msg/$name`.
macro_rules! ros_message {
    ($ty:ty, $pkg:literal, $name:literal) => {
        impl $crate::RosMessage for $ty {
            const ROS_TYPE: &'static str = concat!($pkg, "/msg/", $name);
            const DDS_TYPE: &'static str = concat!($pkg, "::msg::dds_::", $name, "_");
        }
    };
}
pub(crate) use ros_message;

/// Implements [`RosMessage`] for `$ty` as the `$part` (`Goal`, `Result` or `Feedback`) of the
/// action `$pkg/action/$name`.
macro_rules! ros_action_part {
    ($ty:ty, $pkg:literal, $name:literal, $part:literal) => {
        impl $crate::RosMessage for $ty {
            const ROS_TYPE: &'static str = concat!($pkg, "/action/", $name, "_", $part);
            const DDS_TYPE: &'static str = concat!($pkg, "::action::dds_::", $name, "_", $part, "_");
        }
    };
}
pub(crate) use ros_action_part;

/// Why a CDR buffer does not decode as the message type; each message is one line that names the
/// type. A string without its NUL or with bad UTF-8, a `bool` other than 0 or 1, and the like
/// are [`MsgError::Malformed`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MsgError {
    /// The buffer is shorter than the 4-byte encapsulation header.
    #[error("{ty}: {len} bytes cannot hold the 4-byte CDR encapsulation header; pass the whole serialized message")]
    NoHeader {
        /// The ROS type being decoded ([`RosMessage::ROS_TYPE`]).
        ty: &'static str,
        /// The buffer's length, bytes.
        len: usize,
    },
    /// The encapsulation identifier (the header's first two bytes) is neither plain CDR little
    /// endian (`00 01`) nor big endian (`00 00`).
    #[error("{ty}: encapsulation {found:02x?} is not plain CDR (00 01 little endian or 00 00 big endian); XCDR2 and parameter lists are not supported")]
    BadEncapsulation {
        /// The ROS type being decoded ([`RosMessage::ROS_TYPE`]).
        ty: &'static str,
        /// The two identifier bytes found.
        found: [u8; 2],
    },
    /// The buffer ends inside a field, or a string or sequence length runs past its end.
    #[error("{ty}: truncated CDR: the {len}-byte buffer ends inside a field (or a length runs past its end)")]
    Truncated {
        /// The ROS type being decoded ([`RosMessage::ROS_TYPE`]).
        ty: &'static str,
        /// The whole buffer's length, header included, bytes.
        len: usize,
    },
    /// Any other decoding failure: a string without its NUL or not UTF-8, a `bool` other than 0
    /// or 1, and the like.
    #[error("{ty}: malformed CDR: {message}")]
    Malformed {
        /// The ROS type being decoded ([`RosMessage::ROS_TYPE`]).
        ty: &'static str,
        /// The decoder's description of what is wrong.
        message: String,
    },
    /// More than 3 bytes (the most alignment padding can leave) follow the decoded message.
    #[error("{ty}: {extra} bytes follow the message (at most 3 of padding are allowed); is the buffer really a {ty}?")]
    TrailingBytes {
        /// The ROS type being decoded ([`RosMessage::ROS_TYPE`]).
        ty: &'static str,
        /// How many bytes follow the message.
        extra: usize,
    },
}

/// Serializes `message` as little-endian CDR with its encapsulation header (`00 01 00 00`), the
/// bytes a ROS 2 publisher on a little-endian machine sends.
///
/// ```
/// use rung_msgs::{to_cdr, builtin_interfaces::Time, std_msgs::Header};
/// let header = Header { stamp: Time { sec: 1, nanosec: 2 }, frame_id: "map".into() };
/// assert_eq!(to_cdr(&header), [0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0, b'm', b'a', b'p', 0]);
/// ```
pub fn to_cdr<T: RosMessage>(message: &T) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&CDR_LE);
    out.extend_from_slice(&[0, 0]);
    // Writing into a Vec cannot fail, and every sequence of these types knows its length.
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, message).expect("ROS messages always serialize to CDR");
    out
}

/// Deserializes a CDR buffer with its encapsulation header (little or big endian) as `T`.
///
/// Malformed input (truncated, a wrong header, a string without its NUL or not UTF-8, a length
/// past the end, many trailing bytes) is an error, never a panic.
///
/// ```
/// use rung_msgs::{from_cdr, to_cdr, geometry_msgs::Vector3, MsgError};
/// let v = Vector3 { x: 1.0, y: 2.0, z: 3.0 };
/// assert_eq!(from_cdr::<Vector3>(&to_cdr(&v)).unwrap(), v);
/// let err = from_cdr::<Vector3>(&to_cdr(&v)[..20]).unwrap_err();
/// assert!(matches!(err, MsgError::Truncated { .. }), "{err}");
/// ```
pub fn from_cdr<T: RosMessage>(bytes: &[u8]) -> Result<T, MsgError> {
    let ty = T::ROS_TYPE;
    if bytes.len() < 4 {
        return Err(MsgError::NoHeader { ty, len: bytes.len() });
    }
    let body = &bytes[4..];
    let decoded = match [bytes[0], bytes[1]] {
        CDR_LE => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        CDR_BE => cdr_encoding::from_bytes::<T, BigEndian>(body),
        found => return Err(MsgError::BadEncapsulation { ty, found }),
    };
    let (message, consumed) = decoded.map_err(|e| match e {
        cdr_encoding::Error::Eof => MsgError::Truncated { ty, len: bytes.len() },
        other => MsgError::Malformed { ty, message: other.to_string() },
    })?;
    let extra = body.len().saturating_sub(consumed);
    if extra > 3 {
        return Err(MsgError::TrailingBytes { ty, extra });
    }
    Ok(message)
}

/// The bytes of a CDR string (length counts the NUL) as a `String`, refusing a missing NUL and
/// bad UTF-8 (`cdr-encoding` alone would drop whatever the last byte is).
struct StringVisitor;

impl<'de> Visitor<'de> for StringVisitor {
    type Value = String;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a NUL-terminated UTF-8 string")
    }

    fn visit_bytes<E: de::Error>(self, bytes: &[u8]) -> Result<String, E> {
        match bytes.split_last() {
            Some((0, text)) => std::str::from_utf8(text)
                .map(str::to_string)
                .map_err(|e| E::custom(format!("a string is not valid UTF-8 ({e})"))),
            Some((last, _)) => {
                Err(E::custom(format!("a {}-byte string ends with {last:#04x}, not its NUL terminator", bytes.len())))
            }
            None => Err(E::custom("a string has length 0; CDR strings count their NUL terminator")),
        }
    }

    fn visit_str<E: de::Error>(self, text: &str) -> Result<String, E> {
        Ok(text.to_string())
    }
}

/// `#[serde(with = "ros_string")]` for `string` fields.
pub(crate) mod ros_string {
    use super::*;

    pub fn serialize<S: Serializer>(text: &str, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(text)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
        // A CDR string is an octet sequence whose last byte is NUL: read it as bytes and check.
        d.deserialize_bytes(StringVisitor)
    }
}

/// One `string` inside a `string[]`.
#[derive(Serialize, Deserialize)]
#[serde(transparent)]
struct RosString(#[serde(with = "ros_string")] String);

/// `#[serde(with = "ros_strings")]` for `string[]` fields.
pub(crate) mod ros_strings {
    use super::*;

    pub fn serialize<S: Serializer>(texts: &[String], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(texts.iter().map(|t| t.as_str()))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
        Ok(Vec::<RosString>::deserialize(d)?.into_iter().map(|s| s.0).collect())
    }
}

/// `#[serde(with = "ros_bytes")]` for `uint8[]` fields: a `u32` count and the bytes, read and
/// written in one piece rather than byte by byte.
pub(crate) mod ros_bytes {
    use super::*;

    pub fn serialize<S: Serializer>(bytes: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(bytes)
    }

    struct BytesVisitor;

    impl<'de> Visitor<'de> for BytesVisitor {
        type Value = Vec<u8>;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a byte sequence")
        }

        fn visit_bytes<E: de::Error>(self, bytes: &[u8]) -> Result<Vec<u8>, E> {
            Ok(bytes.to_vec())
        }

        fn visit_byte_buf<E: de::Error>(self, bytes: Vec<u8>) -> Result<Vec<u8>, E> {
            Ok(bytes)
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
            let mut out = Vec::new();
            while let Some(b) = seq.next_element()? {
                out.push(b);
            }
            Ok(out)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        d.deserialize_byte_buf(BytesVisitor)
    }
}

/// `#[serde(with = "ros_array")]` for fixed arrays longer than serde's 32 (`float64[36]`).
pub(crate) mod ros_array {
    use super::*;

    pub fn serialize<S: Serializer, const N: usize>(values: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        let mut tuple = s.serialize_tuple(N)?;
        for v in values {
            tuple.serialize_element(v)?;
        }
        tuple.end()
    }

    struct ArrayVisitor<const N: usize>;

    impl<'de, const N: usize> Visitor<'de> for ArrayVisitor<N> {
        type Value = [f64; N];

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "{N} float64 values")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; N], A::Error> {
            let mut out = [0.0; N];
            for (i, slot) in out.iter_mut().enumerate() {
                *slot = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(i, &self))?;
            }
            Ok(out)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        d.deserialize_tuple(N, ArrayVisitor::<N>)
    }
}
