/* The scene files of a folder (a melt --states folder), for the commands
 * that take a whole sequence: render --sequence, export DIR OUT.xmf. */
#ifndef SNOWTOOL_CLI_STATES_H
#define SNOWTOOL_CLI_STATES_H

/* The paths DIR/NAME of `dir`'s .h5 files, sorted by name; NULL with
 * *count = 0 if none or the folder cannot be read. Free with cli_free_states. */
char **cli_list_states(const char *dir, int *count);
void cli_free_states(char **paths, int count);

#endif
