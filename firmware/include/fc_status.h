/* Status codes shared by the core: functions returning int give FC_OK or one of these. */
#ifndef FC_STATUS_H
#define FC_STATUS_H

#define FC_OK 0
#define FC_ERR_BOUNDS (-1)  /* index or count outside the buffer */
#define FC_ERR_INVALID (-2) /* not finite, non-positive duration, unknown type, gated */
#define FC_ERR_STATE (-3)   /* not allowed in the current commander state */

#endif
