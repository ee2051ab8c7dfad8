/* Test-only stand-in for Windows' bcryptprimitives.dll, which wine 8.0 (Debian 12) lacks:
 * Rust's std imports ProcessPrng from it on Windows 10 and later, so without it the FMU's
 * DLL fails to load under that wine (error 126). ProcessPrng fills a buffer with random
 * bytes; here it forwards to advapi32's SystemFunction036 (RtlGenRandom). Built with
 * `zig cc -target x86_64-windows-gnu -shared` by crates/fmu-pack/tests/wine.rs and placed
 * next to the FMU's DLL only for that test. Real Windows has the DLL; no FMU ships this. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
