//! Columns that hold at most so many rows: when full, every other row is dropped and only
//! every other row offered is taken from then on, so that a run of any length fits and
//! what is kept stays evenly spaced. Nothing is allocated after construction.

/// How many rows a column set takes and which of the offered rows it keeps.
#[derive(Clone, Copy, Debug)]
pub struct Thinning {
    capacity: usize,
    /// Rows kept.
    len: usize,
    /// Every `stride`-th row offered is kept.
    stride: usize,
    offered: usize,
}

impl Thinning {
    /// Room for `capacity` rows (at least 2).
    pub fn new(capacity: usize) -> Thinning {
        Thinning {
            capacity: capacity.max(2),
            len: 0,
            stride: 1,
            offered: 0,
        }
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Every how many offered rows one is kept.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Whether the next offered row is kept; `true` with `halve` set means the columns
    /// must first drop every other row ([`keep_even`]).
    pub fn offer(&mut self) -> Take {
        let take = self.offered.is_multiple_of(self.stride);
        self.offered += 1;
        if !take {
            return Take::Skip;
        }
        if self.len < self.capacity {
            self.len += 1;
            return Take::Keep { halve: false };
        }
        // Full: keep rows 0, 2, 4, … and the strides double; the row offered now is at an
        // even multiple of the old stride exactly when the new stride takes it.
        self.len = self.len.div_ceil(2);
        self.stride *= 2;
        match (self.offered - 1).is_multiple_of(self.stride) {
            true => {
                self.len += 1;
                Take::Keep { halve: true }
            }
            false => Take::Halve,
        }
    }
}

/// What to do with an offered row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Take {
    Skip,
    /// Drop every other row, then push this one when `halve`; else just push.
    Keep {
        halve: bool,
    },
    /// Drop every other row and do not push this one.
    Halve,
}

/// Keeps rows 0, 2, 4, … of a column whose rows are `width` values wide, in place.
pub fn keep_even<T: Copy>(column: &mut Vec<T>, width: usize) {
    let rows = column.len() / width;
    for (to, from) in (0..rows).step_by(2).enumerate() {
        column.copy_within(from * width..(from + 1) * width, to * width);
    }
    column.truncate(rows.div_ceil(2) * width);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Offered rows 0..n into a store of 8: what is kept is every stride-th row offered,
    /// evenly spaced from 0, never more than 8, and the same as a plain filter would keep.
    #[test]
    fn kept_rows_are_evenly_spaced_and_bounded() {
        for n in [1usize, 7, 8, 9, 16, 17, 100, 1000, 1023] {
            let mut thin = Thinning::new(8);
            let mut kept: Vec<usize> = Vec::with_capacity(8);
            for i in 0..n {
                match thin.offer() {
                    Take::Skip => {}
                    Take::Keep { halve } => {
                        if halve {
                            keep_even(&mut kept, 1);
                        }
                        kept.push(i);
                    }
                    Take::Halve => keep_even(&mut kept, 1),
                }
                assert!(kept.len() <= 8 && kept.len() == thin.len());
            }
            let expected: Vec<usize> = (0..n).filter(|i| i % thin.stride() == 0).collect();
            assert_eq!(kept, expected, "n = {n}");
        }
    }

    #[test]
    fn wide_rows_keep_their_values_together() {
        let mut v = vec![0, 0, 1, 1, 2, 2, 3, 3, 4, 4];
        keep_even(&mut v, 2);
        assert_eq!(v, [0, 0, 2, 2, 4, 4]);
    }
}
