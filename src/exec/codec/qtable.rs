//! The final Q-table's encoding: a dictionary of the values' top 16 bits, then per value
//! a control byte and the low 6 bytes (or an escape and the 8 raw bytes).

use super::bytes::{Reader, varint};

pub(super) const Q_ESCAPE: u8 = 0xFF;
pub(super) const Q_DICT_MAX: usize = 127;

/// The Q dictionary's index of a value's top 16 bits: open addressing in 256 slots
/// (the dictionary holds at most 127), no hashing library, no allocation.
pub(super) struct Tops {
    list: Vec<u16>,
    slots: [(u16, u8); 256],
}

impl Tops {
    const EMPTY: u8 = 0xFF;

    pub(super) fn slot(&self, top: u16) -> (usize, Option<u8>) {
        let mut i = usize::from((top.wrapping_mul(0x9E37) >> 8) as u8);
        loop {
            match self.slots[i] {
                (_, Self::EMPTY) => return (i, None),
                (t, v) if t == top => return (i, Some(v)),
                _ => i = (i + 1) & 0xFF,
            }
        }
    }

    pub(super) fn new(q: &[f64]) -> Self {
        let mut t = Tops {
            list: Vec::with_capacity(Q_DICT_MAX),
            slots: [(0, Self::EMPTY); 256],
        };
        for v in q {
            if t.list.len() >= Q_DICT_MAX {
                break;
            }
            let top = (v.to_bits() >> 48) as u16;
            if let (i, None) = t.slot(top) {
                t.slots[i] = (top, t.list.len() as u8);
                t.list.push(top);
            }
        }
        t
    }
}

pub(super) fn encode_q(q: &[f64], out: &mut Vec<u8>) {
    varint(out, q.len() as u64);
    let tops = Tops::new(q);
    varint(out, tops.list.len() as u64);
    for t in &tops.list {
        out.extend(t.to_le_bytes());
    }
    for v in q {
        let bits = v.to_bits();
        match tops.slot((bits >> 48) as u16).1 {
            Some(i) if bits & 0xFFFF_FFFF_FFFF == 0 => out.push(i | 0x80),
            Some(i) => {
                out.push(i);
                out.extend(&bits.to_le_bytes()[..6]);
            }
            None => {
                out.push(Q_ESCAPE);
                out.extend(bits.to_le_bytes());
            }
        }
    }
}

pub(super) fn decode_q(r: &mut Reader, max_q: usize) -> Option<Vec<f64>> {
    let n = r.count(1)?;
    if n > max_q {
        return None;
    }
    let n_tops = r.count(2)?;
    if n_tops > Q_DICT_MAX {
        return None;
    }
    let mut tops = Vec::with_capacity(n_tops);
    for _ in 0..n_tops {
        let (b, rest) = r.0.split_first_chunk::<2>()?;
        r.0 = rest;
        tops.push(u64::from(u16::from_le_bytes(*b)));
    }
    let mut q = Vec::with_capacity(n);
    for _ in 0..n {
        let c = r.u8()?;
        let bits = if c == Q_ESCAPE {
            r.u64()?
        } else {
            let top = *tops.get(usize::from(c & 0x7F))? << 48;
            if c & 0x80 != 0 {
                top
            } else {
                let (b, rest) = r.0.split_first_chunk::<6>()?;
                r.0 = rest;
                let mut low = [0u8; 8];
                low[..6].copy_from_slice(b);
                top | u64::from_le_bytes(low)
            }
        };
        q.push(f64::from_bits(bits));
    }
    Some(q)
}
