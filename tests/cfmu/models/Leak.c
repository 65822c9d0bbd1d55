/* Leak: Gain (y = k u) whose every instantiation maps memory it never unmaps, 8 memory maps
 * (as a third-party FMU that leaks per instance would): a process running it again and again
 * runs out of memory maps, which campaign workers must be replaced before. */
#include <stddef.h>
#include <sys/mman.h>

#define GAIN_GUID "{9c4a7e12-3b6d-4f08-a5e1-2d8f6b0c7e35}"
#define GAIN_ONCE fmi2False
#define GAIN_START_HOOK leak_maps

static void leak_maps(void) {
    enum { PAGE = 4096, PAGES = 16 };
    char *p = mmap(NULL, PAGES * PAGE, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) return;
    for (int i = 1; i < PAGES; i += 2) /* a readable page between inaccessible ones: maps apart */
        mprotect(p + i * PAGE, PAGE, PROT_READ);
}

#include "Gain.c"
