//! Chunked, typed storage for one component type inside one archetype.
//!
//! A [`Column<T>`] is a dense sequence of rows split into chunks of at most
//! [`CHUNK_CAPACITY`] rows: row `r` lives in chunk `r / CHUNK_CAPACITY` at
//! offset `r % CHUNK_CAPACITY`. Every chunk but the last is full, so the chunks
//! of all columns of one archetype line up and a query can hand out one chunk
//! of each as plain slices of equal length.
//!
//! The archetype holds its columns as `Box<dyn ErasedColumn>`; code that knows
//! `T` gets the typed column back through [`std::any::Any`] downcasting, which
//! is checked and needs no `unsafe`.

use std::any::Any;

/// Rows per chunk: each chunk of a column (and of an archetype's entity list)
/// holds at most this many rows and is allocated with exactly this capacity.
pub const CHUNK_CAPACITY: usize = 128;

/// A dense, chunked sequence of values of one type.
#[derive(Debug)]
pub(crate) struct Column<T> {
    /// Every chunk is non-empty, allocated with `CHUNK_CAPACITY`, and all but
    /// the last are full.
    chunks: Vec<Vec<T>>,
    /// Total number of rows over all chunks.
    len: usize,
}

impl<T> Default for Column<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T> Column<T> {
    /// An empty column; no chunk is allocated until the first push.
    pub(crate) fn new() -> Self {
        Self {
            chunks: Vec::new(),
            len: 0,
        }
    }

    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Appends `value` as the new last row.
    pub(crate) fn push(&mut self, value: T) {
        match self.chunks.last_mut() {
            Some(chunk) if chunk.len() < CHUNK_CAPACITY => chunk.push(value),
            _ => {
                let mut chunk = Vec::with_capacity(CHUNK_CAPACITY);
                chunk.push(value);
                self.chunks.push(chunk);
            }
        }
        self.len += 1;
    }

    /// Removes row `row` and returns its value; the last row moves into the
    /// hole, so only the row index of that last value changes.
    ///
    /// # Panics
    /// If `row >= self.len()`.
    pub(crate) fn swap_remove(&mut self, row: usize) -> T {
        assert!(row < self.len, "row {row} out of bounds ({})", self.len);
        let last_chunk = self.chunks.last_mut().expect("non-empty column");
        let last = last_chunk.pop().expect("chunks are never empty");
        if last_chunk.is_empty() {
            self.chunks.pop();
        }
        self.len -= 1;
        if row == self.len {
            last
        } else {
            let slot = &mut self.chunks[row / CHUNK_CAPACITY][row % CHUNK_CAPACITY];
            std::mem::replace(slot, last)
        }
    }

    /// The value at `row`, if in bounds.
    pub(crate) fn get(&self, row: usize) -> Option<&T> {
        self.chunks
            .get(row / CHUNK_CAPACITY)?
            .get(row % CHUNK_CAPACITY)
    }

    /// The value at `row`, mutably, if in bounds.
    pub(crate) fn get_mut(&mut self, row: usize) -> Option<&mut T> {
        self.chunks
            .get_mut(row / CHUNK_CAPACITY)?
            .get_mut(row % CHUNK_CAPACITY)
    }

    /// The chunks in row order, as slices.
    pub(crate) fn chunks(&self) -> ChunkIter<'_, T> {
        self.chunks.iter().map(Vec::as_slice)
    }

    /// The chunks in row order, as disjoint mutable slices.
    pub(crate) fn chunks_mut(&mut self) -> ChunkIterMut<'_, T> {
        self.chunks.iter_mut().map(Vec::as_mut_slice)
    }
}

/// Iterator over a column's chunks as shared slices.
pub(crate) type ChunkIter<'a, T> =
    std::iter::Map<std::slice::Iter<'a, Vec<T>>, fn(&'a Vec<T>) -> &'a [T]>;

/// Iterator over a column's chunks as mutable slices.
pub(crate) type ChunkIterMut<'a, T> =
    std::iter::Map<std::slice::IterMut<'a, Vec<T>>, fn(&'a mut Vec<T>) -> &'a mut [T]>;

/// A [`Column<T>`] with `T` erased, so that one archetype can hold columns of
/// different types in one `Vec<Box<dyn ErasedColumn>>`.
pub(crate) trait ErasedColumn: Any + Send + Sync {
    /// Number of rows.
    fn len(&self) -> usize;

    /// Swap-removes row `row` and pushes its value onto the end of `dst`.
    ///
    /// # Panics
    /// If `dst` is not a column of the same type, or `row` is out of bounds.
    fn swap_remove_into(&mut self, row: usize, dst: &mut dyn ErasedColumn);

    /// Swap-removes row `row` and drops its value.
    ///
    /// # Panics
    /// If `row` is out of bounds.
    fn swap_remove_drop(&mut self, row: usize);

    /// A new, empty column of the same type.
    fn new_empty(&self) -> Box<dyn ErasedColumn>;

    /// `self` as [`Any`], to downcast to the typed [`Column<T>`].
    fn as_any(&self) -> &dyn Any;

    /// `self` as mutable [`Any`], to downcast to the typed [`Column<T>`].
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Send + Sync + 'static> ErasedColumn for Column<T> {
    fn len(&self) -> usize {
        self.len
    }

    fn swap_remove_into(&mut self, row: usize, dst: &mut dyn ErasedColumn) {
        let dst = dst
            .as_any_mut()
            .downcast_mut::<Column<T>>()
            .expect("swap_remove_into: destination column has another type");
        dst.push(self.swap_remove(row));
    }

    fn swap_remove_drop(&mut self, row: usize) {
        drop(self.swap_remove(row));
    }

    fn new_empty(&self) -> Box<dyn ErasedColumn> {
        Box::new(Column::<T>::new())
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column_of(n: usize) -> Column<usize> {
        let mut column = Column::new();
        (0..n).for_each(|i| column.push(i));
        column
    }

    #[test]
    fn chunks_are_full_except_the_last() {
        let n = 2 * CHUNK_CAPACITY + 5;
        let column = column_of(n);
        let lens: Vec<usize> = column.chunks().map(<[usize]>::len).collect();
        assert_eq!(lens, [CHUNK_CAPACITY, CHUNK_CAPACITY, 5]);
        assert!(column.chunks.iter().all(|c| c.capacity() == CHUNK_CAPACITY));
        let flat: Vec<usize> = column.chunks().flatten().copied().collect();
        assert_eq!(flat, (0..n).collect::<Vec<_>>());
        assert_eq!(column.get(CHUNK_CAPACITY + 1), Some(&(CHUNK_CAPACITY + 1)));
        assert_eq!(column.get(n), None);
    }

    #[test]
    fn swap_remove_moves_the_last_row_into_the_hole() {
        let n = CHUNK_CAPACITY + 1;
        let mut column = column_of(n);
        assert_eq!(column.swap_remove(3), 3);
        assert_eq!(column.get(3), Some(&(n - 1)));
        assert_eq!(column.len(), CHUNK_CAPACITY);
        // The emptied trailing chunk is released, so no chunk is ever empty.
        assert_eq!(column.chunks().count(), 1);
        assert_eq!(column.swap_remove(CHUNK_CAPACITY - 1), CHUNK_CAPACITY - 1);
        assert_eq!(column.len(), CHUNK_CAPACITY - 1);
    }

    #[test]
    fn erased_moves_between_columns_of_one_type() {
        let mut src: Box<dyn ErasedColumn> = Box::new(column_of(3));
        let mut dst = src.new_empty();
        src.swap_remove_into(0, dst.as_mut());
        src.swap_remove_drop(0);
        assert_eq!(src.len(), 1);
        let dst = dst.as_any().downcast_ref::<Column<usize>>().unwrap();
        assert_eq!(dst.get(0), Some(&0));
        let src = src.as_any_mut().downcast_mut::<Column<usize>>().unwrap();
        assert_eq!(src.get_mut(0).copied(), Some(1));
    }

    #[test]
    #[should_panic(expected = "another type")]
    fn erased_move_into_another_type_panics() {
        let mut src: Box<dyn ErasedColumn> = Box::new(column_of(1));
        let mut dst: Box<dyn ErasedColumn> = Box::new(Column::<u8>::new());
        src.swap_remove_into(0, dst.as_mut());
    }
}
