//! Samples as BLOBs: little-endian f64, 8 bytes each, no header. A column
//! whose samples are all one value (a moving force's contact force, its
//! axle load) is stored as that one value.

use super::StoreError;

/// A column of a series: [`encode`], or its one value when every sample is
/// it (bit for bit).
pub(super) fn encode_column(values: &[f64]) -> Vec<u8> {
    match values.split_first() {
        Some((first, rest)) if rest.iter().all(|v| v.to_bits() == first.to_bits()) => {
            encode(&[*first])
        }
        _ => encode(values),
    }
}

/// The inverse of [`encode_column`] for a series of `samples` samples.
pub(super) fn decode_column(bytes: &[u8], samples: usize) -> Result<Vec<f64>, StoreError> {
    let values = decode(bytes)?;
    match values.len() {
        1 => Ok(vec![values[0]; samples]),
        n if n == samples => Ok(values),
        n => Err(StoreError::Corrupt(format!(
            "a column of {n} samples in a series of {samples}"
        ))),
    }
}

/// `values` as little-endian f64 bytes.
pub(super) fn encode(values: &[f64]) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * 8);
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// The inverse of [`encode`].
pub(super) fn decode(bytes: &[u8]) -> Result<Vec<f64>, StoreError> {
    if !bytes.len().is_multiple_of(8) {
        return Err(StoreError::Corrupt(format!(
            "sample blob of {} bytes is not a whole number of f64",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8")))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_bit_for_bit() {
        let v = [0.0, -0.0, 1.5, -2.25e-300, f64::MAX, f64::MIN_POSITIVE];
        let back = decode(&encode(&v)).unwrap();
        let bits = |x: &[f64]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&v));
    }

    #[test]
    fn a_constant_column_is_one_value() {
        let constant = vec![85_000.0; 1000];
        assert_eq!(encode_column(&constant).len(), 8);
        assert_eq!(
            decode_column(&encode_column(&constant), 1000).unwrap(),
            constant
        );
        // -0.0 and 0.0 differ in their bits: not one value.
        let signed = [0.0, -0.0, 0.0];
        assert_eq!(encode_column(&signed).len(), 24);
        let back = decode_column(&encode_column(&signed), 3).unwrap();
        assert_eq!(back[1].to_bits(), (-0.0f64).to_bits());
        assert!(decode_column(&encode(&[1.0, 2.0]), 3).is_err());
        assert_eq!(
            decode_column(&encode_column(&[]), 0).unwrap(),
            Vec::<f64>::new()
        );
    }

    #[test]
    fn a_torn_blob_is_corrupt() {
        assert!(decode(&[0u8; 7]).is_err());
    }
}
