//! The codec's byte-level pieces: LEB128 varints, a reader that checks every length,
//! value lists and sequences with consecutive repeats stored once.

/// LEB128 unsigned varint.
pub(super) fn varint(out: &mut Vec<u8>, mut x: u64) {
    while x >= 0x80 {
        out.push((x as u8) | 0x80);
        x >>= 7;
    }
    out.push(x as u8);
}

/// A cursor over a payload; every read checks the length.
pub(super) struct Reader<'a>(pub(super) &'a [u8]);

impl Reader<'_> {
    pub(super) fn u64(&mut self) -> Option<u64> {
        let (head, rest) = self.0.split_first_chunk::<8>()?;
        self.0 = rest;
        Some(u64::from_le_bytes(*head))
    }
    pub(super) fn u8(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
    pub(super) fn varint(&mut self) -> Option<u64> {
        let mut x = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.u8()?;
            let part = u64::from(b & 0x7F);
            if shift == 63 && part > 1 {
                return None;
            }
            x |= part << shift;
            if b & 0x80 == 0 {
                return Some(x);
            }
        }
        None
    }
    /// A count of items of at least `size` bytes each that must fit in what is left.
    pub(super) fn count(&mut self, size: usize) -> Option<usize> {
        let n = usize::try_from(self.varint()?).ok()?;
        (n.checked_mul(size)? <= self.0.len()).then_some(n)
    }
    pub(super) fn values(&mut self) -> Option<Vec<u64>> {
        let n = self.count(8)?;
        (0..n).map(|_| self.u64()).collect()
    }
}

pub(super) fn put_values(out: &mut Vec<u8>, list: &[u64]) {
    varint(out, list.len() as u64);
    for b in list {
        out.extend(b.to_le_bytes());
    }
}

/// A sequence with consecutive repeats stored once: `(x << 1 | repeated)`, then the
/// repeat count minus 2 when repeated.
pub(super) fn put_repeats(out: &mut Vec<u8>, items: impl Iterator<Item = u64>) {
    let mut items = items.peekable();
    while let Some(x) = items.next() {
        let mut n = 1u64;
        while items.peek() == Some(&x) {
            items.next();
            n += 1;
        }
        if n == 1 {
            varint(out, x << 1);
        } else {
            varint(out, (x << 1) | 1);
            varint(out, n - 2);
        }
    }
}

/// Read `count` items written by [`put_repeats`], each below `bound`.
pub(super) fn get_repeats(r: &mut Reader, count: u64, bound: u64) -> Option<Vec<u64>> {
    let mut v = Vec::with_capacity(count.min(r.0.len() as u64) as usize);
    while (v.len() as u64) < count {
        let h = r.varint()?;
        let x = h >> 1;
        if x >= bound {
            return None;
        }
        let n = if h & 1 == 1 {
            r.varint()?.checked_add(2)?
        } else {
            1
        };
        if n > count - v.len() as u64 {
            return None;
        }
        v.extend(std::iter::repeat_n(x, n as usize));
    }
    Some(v)
}
