/* The scene files of a folder, sorted by name (cli_states.h). */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_states.h"

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

char **cli_list_states(const char *dir, int *count)
{
    *count = 0;
    DIR *d = opendir(dir);
    if (d == NULL) return NULL;
    char **names = NULL;
    int cap = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        size_t n = strlen(e->d_name);
        if (n < 4 || strcmp(e->d_name + n - 3, ".h5") != 0) continue;
        if (*count == cap) {
            cap = cap ? 2 * cap : 64;
            char **grown = realloc(names, (size_t)cap * sizeof *names);
            if (grown == NULL) break;
            names = grown;
        }
        size_t len = strlen(dir) + n + 2;
        names[*count] = malloc(len);
        if (names[*count] == NULL) break;
        snprintf(names[*count], len, "%s/%s", dir, e->d_name);
        ++*count;
    }
    closedir(d);
    if (*count > 0) qsort(names, (size_t)*count, sizeof *names, compare_names);
    return names;
}

void cli_free_states(char **paths, int count)
{
    for (int i = 0; i < count; ++i) free(paths[i]);
    free(paths);
}
