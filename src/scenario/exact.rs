//! Fixed-size arrays read at exactly their length. serde's `[T; N]` reads the first N elements
//! and leaves the rest to the format, and the `toml` crate drops them: `[0.0, -9810.0, 0.0, 1.0]`
//! would be read as a 3-vector. `#[serde(deserialize_with = "exact::array")]` refuses it with
//! serde's own wording, as for a short array: "invalid length 4, expected an array of length 3".
//! Nested arrays (`[[u8; 3]; 5]`) are checked at every level.

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// `deserialize_with` for a fixed-size array field (of numbers, or of such arrays).
pub(super) fn array<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Exact<'de>,
{
    T::deserialize_exact(d)
}

/// A value read with every fixed-size array in it checked for its exact length.
pub(super) trait Exact<'de>: Sized {
    fn deserialize_exact<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
}

macro_rules! scalar {
    ($($t:ty),*) => {$(
        impl<'de> Exact<'de> for $t {
            fn deserialize_exact<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                <$t>::deserialize(d)
            }
        }
    )*};
}
scalar!(f64, f32, u8, u16, u32, u64, i32, i64, usize);

/// One element, read through [`Exact`].
struct Element<T>(T);

impl<'de, T: Exact<'de>> Deserialize<'de> for Element<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        T::deserialize_exact(d).map(Element)
    }
}

struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: Exact<'de>, const N: usize> Visitor<'de> for ArrayVisitor<T, N> {
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of length {N}")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let mut items = Vec::with_capacity(N);
        while items.len() < N {
            match seq.next_element::<Element<T>>()? {
                Some(Element(v)) => items.push(v),
                None => return Err(de::Error::invalid_length(items.len(), &self)),
            }
        }
        let mut extra = 0;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(N + extra, &self));
        }
        Ok(items
            .try_into()
            .unwrap_or_else(|_| unreachable!("exactly N elements were read")))
    }
}

impl<'de, T: Exact<'de>, const N: usize> Exact<'de> for [T; N] {
    fn deserialize_exact<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    struct Doc {
        #[serde(deserialize_with = "array")]
        v: [f64; 3],
        #[serde(default, deserialize_with = "array")]
        c: [[u8; 3]; 2],
    }

    fn toml_err(text: &str) -> String {
        toml::from_str::<Doc>(text).unwrap_err().to_string()
    }

    #[test]
    fn exact_lengths_are_read() {
        let d: Doc = toml::from_str("v = [1.0, 2.0, 3.0]\nc = [[1, 2, 3], [4, 5, 6]]").unwrap();
        assert_eq!(d.v, [1.0, 2.0, 3.0]);
        assert_eq!(d.c, [[1, 2, 3], [4, 5, 6]]);
        let d: Doc = serde_json::from_str(r#"{"v": [1, 2, 3]}"#).unwrap();
        assert_eq!(d.c, [[0; 3]; 2]);
    }

    #[test]
    fn long_arrays_are_refused_like_short_ones() {
        assert!(
            toml_err("v = [1.0, 2.0, 3.0, 4.0]")
                .contains("invalid length 4, expected an array of length 3"),
            "{}",
            toml_err("v = [1.0, 2.0, 3.0, 4.0]")
        );
        assert!(
            toml_err("v = [1.0, 2.0]").contains("invalid length 2, expected an array of length 3")
        );
        let inner = toml_err("v = [1.0, 2.0, 3.0]\nc = [[1, 2, 3, 9], [4, 5, 6]]");
        assert!(
            inner.contains("invalid length 4, expected an array of length 3"),
            "{inner}"
        );
        let outer = toml_err("v = [1.0, 2.0, 3.0]\nc = [[1, 2, 3], [4, 5, 6], [7, 8, 9]]");
        assert!(
            outer.contains("invalid length 3, expected an array of length 2"),
            "{outer}"
        );
        let long_json = serde_json::from_str::<Doc>(r#"{"v": [1, 2, 3, 4]}"#).unwrap_err();
        assert!(
            long_json
                .to_string()
                .contains("invalid length 4, expected an array of length 3"),
            "{long_json}"
        );
    }
}
