//! Raw little-endian byte encoding of the engine state: integers as u64, f64 as their IEEE bits, so a
//! restored state continues bit-identically (text float parsing is not exact).

use super::error::{DemError, DemResult};

/// Appends values to a byte buffer.
#[derive(Default)]
pub(crate) struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub fn bool(&mut self, v: bool) {
        self.u64(v as u64);
    }
    pub fn v3(&mut self, v: [f64; 3]) {
        v.iter().for_each(|&x| self.f64(x));
    }
    pub fn v3s(&mut self, v: &[[f64; 3]]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.v3(x));
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.f64(x));
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.u64(x as u64));
    }
    pub fn u64s(&mut self, v: &[u64]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.u64(x));
    }
    pub fn bools(&mut self, v: &[bool]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.bool(x));
    }
}

/// Reads values back in the order they were written.
pub(crate) struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }
    pub fn u64(&mut self) -> DemResult<u64> {
        let end = self.pos + 8;
        let b = self
            .buf
            .get(self.pos..end)
            .ok_or_else(|| DemError::Checkpoint(format!("truncated at byte {}", self.pos)))?;
        self.pos = end;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    pub fn usize(&mut self) -> DemResult<usize> {
        let v = self.u64()?;
        // A length can never exceed the bytes left (each element takes ≥ 8 bytes).
        if v as usize > self.buf.len() {
            return Err(DemError::Checkpoint(format!(
                "length {v} larger than the checkpoint"
            )));
        }
        Ok(v as usize)
    }
    pub fn u32(&mut self) -> DemResult<u32> {
        let v = self.u64()?;
        u32::try_from(v).map_err(|_| DemError::Checkpoint(format!("value {v} does not fit u32")))
    }
    pub fn f64(&mut self) -> DemResult<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub fn bool(&mut self) -> DemResult<bool> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(DemError::Checkpoint(format!("bool field holds {v}"))),
        }
    }
    pub fn v3(&mut self) -> DemResult<[f64; 3]> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    pub fn v3s(&mut self) -> DemResult<Vec<[f64; 3]>> {
        let n = self.usize()?;
        (0..n).map(|_| self.v3()).collect()
    }
    pub fn f64s(&mut self) -> DemResult<Vec<f64>> {
        let n = self.usize()?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn u32s(&mut self) -> DemResult<Vec<u32>> {
        let n = self.usize()?;
        (0..n).map(|_| self.u32()).collect()
    }
    pub fn u64s(&mut self) -> DemResult<Vec<u64>> {
        let n = self.usize()?;
        (0..n).map(|_| self.u64()).collect()
    }
    pub fn bools(&mut self) -> DemResult<Vec<bool>> {
        let n = self.usize()?;
        (0..n).map(|_| self.bool()).collect()
    }
    pub fn finished(&self) -> bool {
        self.pos == self.buf.len()
    }
}
