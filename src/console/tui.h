/* tui.h — the console: ncurses screen, GNU readline prompt, one poll() loop. */
#ifndef CM_TUI_H
#define CM_TUI_H

#include "console/session.h"

/* Run the console on the session's recording until quit; returns an exit status. */
int cm_tui_run(cm_session *s);

#endif
