//! A universal ("fat") Mach-O from thin 64-bit slices, as `lipo -create` writes it: a
//! big-endian `fat_header` (magic `0xcafebabe`, number of slices), one `fat_arch` per slice
//! (CPU type, CPU subtype, offset, size, alignment as a power of two), then each slice
//! unchanged at an offset aligned to 2^14 bytes (the arm64 page size, also fine for x86_64).
//! Each slice's CPU type is read from its own `mach_header_64`.

use std::path::{Path, PathBuf};

const FAT_MAGIC: u32 = 0xcafe_babe;
/// `MH_MAGIC_64` as it reads from a little-endian file's first four bytes.
const MH_MAGIC_64: u32 = 0xfeed_facf;
/// Slices start at multiples of 2^ALIGN_LOG2.
const ALIGN_LOG2: u32 = 14;

#[derive(Debug, thiserror::Error)]
pub enum FatError {
    #[error("{action} {path}: {source}")]
    Io { action: &'static str, path: PathBuf, source: std::io::Error },
    #[error("{path} is not a little-endian 64-bit Mach-O file")]
    NotMachO64 { path: PathBuf },
    #[error("{first} and {second} have the same CPU type {cputype:#x}")]
    SameCpu { first: PathBuf, second: PathBuf, cputype: u32 },
    #[error("a universal binary needs at least one slice")]
    Empty,
    #[error("the slices are too large for a 32-bit fat header")]
    TooLarge,
}

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// (cputype, cpusubtype) of a thin 64-bit little-endian Mach-O file.
fn cpu_of(bytes: &[u8], path: &Path) -> Result<(u32, u32), FatError> {
    let not_macho = || FatError::NotMachO64 { path: path.to_path_buf() };
    if le_u32(bytes, 0) != Some(MH_MAGIC_64) {
        return Err(not_macho());
    }
    Ok((le_u32(bytes, 4).ok_or_else(not_macho)?, le_u32(bytes, 8).ok_or_else(not_macho)?))
}

fn align_up(x: u64) -> u64 {
    let a = 1u64 << ALIGN_LOG2;
    x.div_ceil(a) * a
}

/// The universal binary of `slices` (in the given order) as bytes.
pub fn universal(slices: &[(PathBuf, Vec<u8>)]) -> Result<Vec<u8>, FatError> {
    if slices.is_empty() {
        return Err(FatError::Empty);
    }
    let mut cpus: Vec<(u32, u32)> = Vec::with_capacity(slices.len());
    for (i, (path, bytes)) in slices.iter().enumerate() {
        let cpu = cpu_of(bytes, path)?;
        if let Some(j) = cpus.iter().position(|c| c.0 == cpu.0) {
            return Err(FatError::SameCpu {
                first: slices[j].0.clone(),
                second: slices[i].0.clone(),
                cputype: cpu.0,
            });
        }
        cpus.push(cpu);
    }
    let header_len = 8 + 20 * slices.len() as u64;
    let mut offsets = Vec::with_capacity(slices.len());
    let mut at = align_up(header_len);
    for (_, bytes) in slices {
        offsets.push(at);
        at = align_up(at + bytes.len() as u64);
    }
    let total =
        offsets.last().copied().unwrap_or(0) + slices.last().map_or(0, |s| s.1.len()) as u64;
    if total > u64::from(u32::MAX) {
        return Err(FatError::TooLarge);
    }
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(&FAT_MAGIC.to_be_bytes());
    out.extend_from_slice(&(slices.len() as u32).to_be_bytes());
    for (((_, bytes), (cputype, cpusubtype)), offset) in slices.iter().zip(&cpus).zip(&offsets) {
        for field in [*cputype, *cpusubtype, *offset as u32, bytes.len() as u32, ALIGN_LOG2] {
            out.extend_from_slice(&field.to_be_bytes());
        }
    }
    for ((_, bytes), offset) in slices.iter().zip(&offsets) {
        out.resize(*offset as usize, 0);
        out.extend_from_slice(bytes);
    }
    Ok(out)
}

/// Reads the thin Mach-O files `slices` and writes their universal binary to `out`.
pub fn write_universal(slices: &[PathBuf], out: &Path) -> Result<(), FatError> {
    let mut read = Vec::with_capacity(slices.len());
    for path in slices {
        let bytes = std::fs::read(path).map_err(|source| FatError::Io {
            action: "reading",
            path: path.clone(),
            source,
        })?;
        read.push((path.clone(), bytes));
    }
    let bytes = universal(&read)?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(|source| FatError::Io {
            action: "creating",
            path: dir.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(out, bytes).map_err(|source| FatError::Io {
        action: "writing",
        path: out.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thin(cputype: u32, cpusubtype: u32, len: usize) -> Vec<u8> {
        let mut b = vec![0u8; len];
        b[0..4].copy_from_slice(&MH_MAGIC_64.to_le_bytes());
        b[4..8].copy_from_slice(&cputype.to_le_bytes());
        b[8..12].copy_from_slice(&cpusubtype.to_le_bytes());
        b[len - 1] = 0xAB;
        b
    }

    fn be(bytes: &[u8], at: usize) -> u32 {
        u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap())
    }

    #[test]
    fn the_fat_header_lists_each_slice_at_an_aligned_offset_with_its_cpu() {
        let x86 = thin(0x0100_0007, 3, 20_000);
        let arm = thin(0x0100_000c, 0, 5_000);
        let fat = universal(&[("x".into(), x86.clone()), ("a".into(), arm.clone())]).unwrap();
        assert_eq!(be(&fat, 0), FAT_MAGIC);
        assert_eq!(be(&fat, 4), 2);
        let arch = |i: usize| -> [u32; 5] { std::array::from_fn(|k| be(&fat, 8 + 20 * i + 4 * k)) };
        assert_eq!(arch(0), [0x0100_0007, 3, 16384, 20_000, 14]);
        assert_eq!(arch(1), [0x0100_000c, 0, 16384 * 3, 5_000, 14]);
        assert_eq!(&fat[16384..16384 + 20_000], &x86[..]);
        assert_eq!(&fat[49152..], &arm[..]);
    }

    #[test]
    fn slices_that_are_not_thin_64_bit_mach_o_or_share_a_cpu_are_refused() {
        let x86 = thin(0x0100_0007, 3, 64);
        assert!(matches!(universal(&[]), Err(FatError::Empty)));
        assert!(matches!(
            universal(&[("elf".into(), b"\x7fELF\x02\x01\x01\0\0\0\0\0".to_vec())]),
            Err(FatError::NotMachO64 { .. })
        ));
        assert!(matches!(
            universal(&[("a".into(), x86.clone()), ("b".into(), x86)]),
            Err(FatError::SameCpu { .. })
        ));
    }
}
