/* Replays scene files through the plain snow_grid_load, each in its own
 * child process, and prints one line per file: the status and message, or
 * how the child died (a signal; under ASan, a non-zero exit after its
 * report). For comparing HDF5 releases on fuzz/hdf5_1.10_crashes/ and on a
 * run's artifacts: fuzz/other_hdf5.sh builds it against another HDF5. */
#include <stdio.h>
#include <stdlib.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#include "snow/io.h"

int main(int argc, char **argv)
{
    unsigned maj, min, rel;
    H5get_libversion(&maj, &min, &rel);
    printf("HDF5 %u.%u.%u\n", maj, min, rel);
    fflush(stdout);
    int died = 0;
    for (int i = 1; i < argc; ++i) {
        pid_t pid = fork();
        if (pid == 0) {
            snow_load_def def = snow_load_def_default();
            def.max_voxels = 1 << 16; /* as the fuzz target */
            snow_grid *g = NULL;
            snow_status rc = snow_grid_load(argv[i], &def, &g);
            printf("%s\t%s\t%s\n", argv[i], snow_status_name(rc), rc == SNOW_OK ? "loaded" : snow_last_error());
            fflush(stdout);
            _exit(0);
        }
        int st = 0;
        if (pid < 0 || waitpid(pid, &st, 0) < 0) return 2;
        if (WIFSIGNALED(st)) printf("%s\tDIED\tsignal %d\n", argv[i], WTERMSIG(st));
        else if (WEXITSTATUS(st) != 0) printf("%s\tDIED\texit status %d (sanitizer report)\n", argv[i], WEXITSTATUS(st));
        died += WIFSIGNALED(st) || WEXITSTATUS(st) != 0;
        fflush(stdout);
    }
    printf("%d of %d died\n", died, argc - 1);
    return 0;
}
