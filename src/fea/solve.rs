//! Sparse direct solve of K u = f by supernodal Cholesky (faer).
//!
//! Why faer and not nalgebra-sparse: faer orders the unknowns with AMD (fill-reducing) and uses a
//! supernodal factorisation; on a 100 489-unknown Laplacian it factors in ~0.2 s where
//! nalgebra-sparse's CscCholesky, which has no fill-reducing ordering, took 10 s and 855 MB
//! (CRATES.md). The symbolic factorisation (ordering + elimination tree) is kept, so a matrix with
//! the same pattern (same mesh and supports, other thickness or material) refactors numerically only.
//! Everything runs with `Par::Seq`: the result does not depend on the rayon thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::SparseColMat;
use faer::{Conj, MatMut, Par, Side};

use super::FeaError;

/// A Cholesky factorisation L Lᵀ = P K Pᵀ of a symmetric positive definite sparse matrix.
pub struct Cholesky {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
}

fn alloc_err(e: impl std::fmt::Debug) -> FeaError {
    FeaError::Factorisation(format!("{e:?}"))
}

impl Cholesky {
    /// Symbolic and numeric factorisation of `k` (lower triangle stored).
    pub fn new(k: &SparseColMat<usize, f64>) -> Result<Cholesky, FeaError> {
        let symbolic = factorize_symbolic_cholesky(
            k.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(alloc_err)?;
        let mut c = Cholesky {
            values: vec![0.0; symbolic.len_val()],
            symbolic,
        };
        c.refactor(k)?;
        Ok(c)
    }

    /// Numeric refactorisation of a matrix with the same sparsity pattern as the one given to
    /// [`Cholesky::new`]. A non-positive pivot means the structure can move as a rigid body or a
    /// mechanism (insufficient supports).
    pub fn refactor(&mut self, k: &SparseColMat<usize, f64>) -> Result<(), FeaError> {
        if k.nrows() != self.symbolic.nrows() {
            return Err(FeaError::Factorisation(format!(
                "matrix has {} rows, the symbolic factorisation {}",
                k.nrows(),
                self.symbolic.nrows()
            )));
        }
        let req = self
            .symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let mut buf = MemBuffer::try_new(req).map_err(alloc_err)?;
        self.symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.values,
                k.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .map_err(|_| FeaError::Singular)?;
        Ok(())
    }

    /// Solves K x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<(), FeaError> {
        let n = self.symbolic.nrows();
        if b.len() != n {
            return Err(FeaError::Factorisation(format!(
                "right-hand side has {} entries, the matrix {n} rows",
                b.len()
            )));
        }
        let req = self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        let mut buf = MemBuffer::try_new(req).map_err(alloc_err)?;
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut buf),
        );
        Ok(())
    }
}
