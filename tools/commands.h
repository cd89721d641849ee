/* The snowtool subcommands, one file each (tools/cmd_<name>.c). */
#ifndef SNOWTOOL_COMMANDS_H
#define SNOWTOOL_COMMANDS_H

int cmd_scene(int argc, char **argv);
int cmd_info(int argc, char **argv);
int cmd_accumulate(int argc, char **argv);
int cmd_fall(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_melt(int argc, char **argv);
int cmd_export(int argc, char **argv);

#endif
