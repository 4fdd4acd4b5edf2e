/* Counts the calls torch makes to MKL's vector maths (VML), for tests/test_op_digests.py (issue 38).
 *
 * libtorch_cpu.so links MKL in and calls its VML entry points (vmsSqrt, vmdLn, ...) through its PLT, so a
 * library preloaded with LD_PRELOAD that defines the same names sees every call. Each wrapper counts the
 * call and forwards it, unchanged, to libtorch_cpu's own definition (found with dlopen(RTLD_NOLOAD) on the
 * path in TORCH_CPU_SO); the counts are printed to stderr at exit, one "VMLCOUNT name count" line each.
 * Every VML vector function takes integers and pointers only (at most four), which pass in registers, so
 * one forwarding signature serves them all. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

typedef long (*vml_fn)(long, long, long, long);

static long counts[64];
static const char *names[64];
static int registered;

static void report(void) {
    for (int i = 0; i < registered; i++)
        if (counts[i]) fprintf(stderr, "VMLCOUNT %s %ld\n", names[i], counts[i]);
}

static vml_fn resolve(const char *name, int *id) {
    static void *torch;
    if (!torch) torch = dlopen(getenv("TORCH_CPU_SO"), RTLD_NOLOAD | RTLD_LAZY);
    vml_fn real = torch ? (vml_fn)dlsym(torch, name) : NULL;
    if (!real) {
        fprintf(stderr, "vml_count: no %s in TORCH_CPU_SO=%s\n", name, getenv("TORCH_CPU_SO"));
        abort();
    }
    if (registered == 0) atexit(report);
    names[registered] = name;
    *id = registered++;
    return real;
}

#define WRAP(name)                                                   \
    long name(long a, long b, long c, long d) {                      \
        static vml_fn real;                                          \
        static int id;                                               \
        if (!real) real = resolve(#name, &id);                       \
        counts[id]++;                                                \
        return real(a, b, c, d);                                     \
    }

WRAP(vmsAcos) WRAP(vmsAsin) WRAP(vmsAtan) WRAP(vmsCos) WRAP(vmsErf) WRAP(vmsErfInv) WRAP(vmsErfc) WRAP(vmsExp)
WRAP(vmsLn) WRAP(vmsLog10) WRAP(vmsLog2) WRAP(vmsSin) WRAP(vmsSqrt) WRAP(vmsTan) WRAP(vmsTanh) WRAP(vmsTrunc)
WRAP(vmdAcos) WRAP(vmdAsin) WRAP(vmdAtan) WRAP(vmdCos) WRAP(vmdErf) WRAP(vmdErfInv) WRAP(vmdErfc) WRAP(vmdExp)
WRAP(vmdLn) WRAP(vmdLog10) WRAP(vmdLog2) WRAP(vmdSin) WRAP(vmdSqrt) WRAP(vmdTan) WRAP(vmdTanh) WRAP(vmdTrunc)
WRAP(vsLn) WRAP(vdLn)
