/* Test-only stand-in for Windows 10's bcryptprimitives.dll, which Wine 8 (Debian 12) lacks: Rust's std imports
 * its ProcessPrng for random numbers (HashMap seeds). It draws the bytes from RtlGenRandom (advapi32's
 * SystemFunction036), which Wine has. tools/cross.sh builds it next to the Windows test programs; it is never
 * put into an FMU (a Windows 10+ machine has the real one). */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) {
            return FALSE;
        }
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
