/**
 * @file adcs_target_syscalls.c
 * @brief The operating-system hooks newlib expects, for a target without an OS.
 *
 * The image itself calls nothing that allocates or does stdio (the parameter table arrives as binary LCM), but
 * newlib's reent layer references these symbols. None of them does real I/O: the frames use the channel of
 * adcs_target_bsp.c. _sbrk serves a small static arena and is locked once stepping starts
 * (adcs_target_arena_lock), so an allocation in the step would exit the emulator instead of going unseen;
 * STATS reports the arena's use (0).
 */
#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/stat.h>

#include "adcs_target.h"

#define ADCS_ARENA_SIZE 4096U
static uint8_t adcs_arena[ADCS_ARENA_SIZE] __attribute__((aligned(8)));
static size_t adcs_arena_used = 0U;
static int adcs_arena_locked = 0;

void adcs_target_arena_lock(void)
{
    adcs_arena_locked = 1;
}

uint32_t adcs_target_arena_used(void)
{
    return (uint32_t)adcs_arena_used;
}

/* Prototypes: newlib declares these only internally. */
void *_sbrk(ptrdiff_t incr);
void _exit(int status);
int _kill(int pid, int sig);
int _getpid(void);
int _write(int fd, const char *buf, int n);
int _read(int fd, char *buf, int n);
int _close(int fd);
int _fstat(int fd, struct stat *st);
int _isatty(int fd);
int _lseek(int fd, int off, int whence);

void *_sbrk(ptrdiff_t incr)
{
    if (adcs_arena_locked) { adcs_semihost_exit(ADCS_TARGET_EXIT_HEAP); }
    if (incr < 0 || (size_t)incr > ADCS_ARENA_SIZE - adcs_arena_used) {
        errno = ENOMEM;
        return (void *)-1;
    }
    void *p = &adcs_arena[adcs_arena_used];
    adcs_arena_used += (size_t)incr;
    return p;
}

void _exit(int status)
{
    adcs_semihost_exit(status);
    for (;;) { }
}

int _kill(int pid, int sig)
{
    (void)pid;
    (void)sig;
    errno = EINVAL;
    return -1;
}

int _getpid(void)
{
    return 1;
}

int _write(int fd, const char *buf, int n)
{
    (void)fd;
    (void)buf;
    (void)n;
    errno = EBADF;
    return -1;
}

int _read(int fd, char *buf, int n)
{
    (void)fd;
    (void)buf;
    (void)n;
    errno = EBADF;
    return -1;
}

int _close(int fd)
{
    (void)fd;
    return -1;
}

int _fstat(int fd, struct stat *st)
{
    (void)fd;
    st->st_mode = S_IFCHR;
    return 0;
}

int _isatty(int fd)
{
    (void)fd;
    return 1;
}

int _lseek(int fd, int off, int whence)
{
    (void)fd;
    (void)off;
    (void)whence;
    return 0;
}
