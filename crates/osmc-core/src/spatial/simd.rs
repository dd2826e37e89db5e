//! Run-time instruction-set dispatch for the per-joint sweeps: a 3-vector fits one AVX2
//! register where SSE2 needs two, and the sweeps are bound by instruction count.

/// Runs `op` compiled for AVX2 (pulp's `V3`) when the CPU has it, else for the baseline.
/// AVX-512 (`V4`) is not used: on 3-vectors it measured slower than AVX2. Rust never fuses
/// a multiply and an add on its own, so every route gives the same bits.
#[inline]
pub(crate) fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return pulp::Simd::vectorize(simd, op);
    }
    op.with_simd(pulp::Scalar::new())
}
