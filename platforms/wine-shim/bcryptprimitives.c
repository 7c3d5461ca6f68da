/*
 * Test-only stand-in for bcryptprimitives.dll under wine 8.0, placed next to the win64 host
 * program by scripts/test-platforms and never put into an FMU.
 *
 * Rust's std (1.78 and later) imports ProcessPrng from bcryptprimitives.dll for its random
 * seeds (HashMap keys). Windows 10 and later have it; wine 8.0 does not, so the FMU's DLL would
 * not load there. This DLL exports ProcessPrng and forwards it to RtlGenRandom
 * (advapi32!SystemFunction036), which wine has.
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
