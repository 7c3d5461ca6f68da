/* Two small win64 DLLs for the tests of tools/build-fmu/src/binary.rs, committed next to this file
 * (the tests read them; they need no MinGW). Rebuild with MinGW-w64 (scripts/cross-setup):
 *
 *   x86_64-w64-mingw32-gcc -O2 -shared -nostdlib -s -Wl,--no-insert-timestamp \
 *       -o fmi2_stub.dll stub_dll.c -lkernel32
 *   x86_64-w64-mingw32-gcc -O2 -shared -nostdlib -s -Wl,--no-insert-timestamp -DFOREIGN \
 *       -o foreign_import.dll stub_dll.c -lkernel32 -lwinpthread
 *
 * fmi2_stub.dll exports every FMI 2.0 Co-Simulation function name (stubs) and imports only
 * KERNEL32.dll; foreign_import.dll exports fmi2DoStep alone and imports libwinpthread-1.dll,
 * a MinGW runtime DLL that a Windows machine does not have. */

__declspec(dllimport) unsigned long __stdcall GetTickCount(void);

int __stdcall DllMainCRTStartup(void *module, unsigned long reason, void *reserved) {
    (void)module;
    (void)reason;
    (void)reserved;
    return 1;
}

#define F(name) __declspec(dllexport) unsigned long name(void) { return GetTickCount(); }

#ifdef FOREIGN
#include <pthread.h>
__declspec(dllexport) unsigned long fmi2DoStep(void) { return (unsigned long)pthread_self(); }
#else
F(fmi2GetTypesPlatform) F(fmi2GetVersion) F(fmi2SetDebugLogging) F(fmi2Instantiate)
F(fmi2FreeInstance) F(fmi2SetupExperiment) F(fmi2EnterInitializationMode)
F(fmi2ExitInitializationMode) F(fmi2Terminate) F(fmi2Reset) F(fmi2GetReal) F(fmi2GetInteger)
F(fmi2GetBoolean) F(fmi2GetString) F(fmi2SetReal) F(fmi2SetInteger) F(fmi2SetBoolean)
F(fmi2SetString) F(fmi2GetFMUstate) F(fmi2SetFMUstate) F(fmi2FreeFMUstate)
F(fmi2SerializedFMUstateSize) F(fmi2SerializeFMUstate) F(fmi2DeSerializeFMUstate)
F(fmi2GetDirectionalDerivative) F(fmi2SetRealInputDerivatives) F(fmi2GetRealOutputDerivatives)
F(fmi2DoStep) F(fmi2CancelStep) F(fmi2GetStatus) F(fmi2GetRealStatus) F(fmi2GetIntegerStatus)
F(fmi2GetBooleanStatus) F(fmi2GetStringStatus)
#endif
