<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../templates/cables.dtd">
<cables default_cable_set="original">
  <cable_set id="original">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 -1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 -0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 -1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 -0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 5" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 -1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 -0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 6" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 7" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 8" attachment_reference="com">
      <properties>
        <force_min>10</force_min>
        <force_max>3000</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 -1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 -0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
  <cable_set id="crossed">
    <cable_ideal name="cable 1" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 -1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 -0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 -1.4 2.2</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 -0.1 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 5" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 -1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 -0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 6" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.9 1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 7" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 8" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>2500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.9 -1.4 -0.1</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 -0.1 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
